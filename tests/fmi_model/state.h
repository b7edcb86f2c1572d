/* the test model's state (tests/fmi_model/interface.py) */
typedef struct {
    double x[3];
    long count;
    int over;
} ModelState;
