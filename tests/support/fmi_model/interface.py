"""A small model for the wrapper's tests (tests/fmi/test_*.py): every variable type, a vector and
a matrix, a parameter check, an input check and an event, with equations simple enough to
check by hand: x(t + h) = x(t) + h gain (u + offset), count the steps taken."""
from fmus.common.interface import Interface, inp, out, param

COUNTER = Interface(
    "Counter",
    "Integrates its input: x' = gain (u + offset); counts steps",
    [
        param("gain", 2.0, "1/s", "Integration gain, > 0"),
        param("offset", (0.0, 0.0, 0.0), "", "Added to the input"),
        param("K", ((1.0, 0.0), (0.0, 1.0)), "", "A matrix, checked to be the identity or zero"),
        param("limit", 10, "", "Largest |x_i| before the event", "Integer"),
        param("enabled", True, "", "Integrate (false: hold x)", "Boolean"),
        param("label", "counter", "", "A text, must not be empty", "String"),
        inp("u", (0.0, 0.0, 0.0), "", "Input"),
        inp("hold", False, "", "Hold x this step", "Boolean"),
        inp("bump", 0, "", "Added to count each step", "Integer"),
        out("x", (0.0, 0.0, 0.0), "", "Integral"),
        out("count", 0, "", "Steps taken (plus the bumps)", "Integer"),
        out("over", False, "", "Some |x_i| exceeds limit", "Boolean"),
    ],
)
