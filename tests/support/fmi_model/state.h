/* the test model's state (tests/support/fmi_model/interface.py) */
typedef struct {
    double x[3];
    long count;
    int over;
} ModelState;
