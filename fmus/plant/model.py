class PlantModel:
    def __init__(self, params, t0, inputs):
        from .interface import PLANT
        self.o = {v.name: v.start for v in PLANT.of("output")}
    def outputs(self): return self.o
    def step(self, t, h, u): return self.o
