/* messages.c: the errors a model reports (model.h), worded as the FMUs have always worded them:
   a variable's value is shown as the interface table groups it, numbers with 9 significant
   digits, a time or a step size as the shortest text that reads back to the same double. */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "model.h"

static const char *special(double x)
{
    if (isnan(x)) return "nan";
    if (isinf(x)) return x > 0 ? "inf" : "-inf";
    return NULL;
}

const char *fmt_g9(char buf[NUM_TEXT], double x)
{
    const char *s = special(x);
    if (s) snprintf(buf, NUM_TEXT, "%s", s);
    else snprintf(buf, NUM_TEXT, "%.9g", x);
    return buf;
}

/* Python's repr of a float: the shortest digits that read back to x, in fixed notation when
   the decimal exponent is in [-4, 16), else as d.ddde+XX */
const char *fmt_repr(char buf[NUM_TEXT], double x)
{
    const char *s = special(x);
    if (s) {
        snprintf(buf, NUM_TEXT, "%s", s);
        return buf;
    }
    char e[NUM_TEXT];
    int p = 1;
    for (; p < 17; p++) {
        snprintf(e, sizeof e, "%.*e", p - 1, x);
        if (strtod(e, NULL) == x) break;
    }
    snprintf(e, sizeof e, "%.*e", p - 1, x);
    /* e = [-]d[.ddd]e[+-]XX: the digits and the exponent */
    char digits[NUM_TEXT];
    int nd = 0, neg = e[0] == '-';
    const char *c = e + neg;
    for (; *c && *c != 'e'; c++)
        if (*c != '.') digits[nd++] = *c;
    while (nd > 1 && digits[nd - 1] == '0') nd--;
    digits[nd] = 0;
    int exp10 = atoi(c + 1);
    char *o = buf;
    if (neg) *o++ = '-';
    if (exp10 < -4 || exp10 >= 16) {
        *o++ = digits[0];
        if (nd > 1) {
            *o++ = '.';
            memcpy(o, digits + 1, nd - 1);
            o += nd - 1;
        }
        snprintf(o, NUM_TEXT - (o - buf), "e%c%02d", exp10 < 0 ? '-' : '+', abs(exp10));
    } else if (exp10 < 0) {
        o += sprintf(o, "0.");
        for (int k = -1; k > exp10; k--) *o++ = '0';
        snprintf(o, NUM_TEXT - (o - buf), "%s", digits);
    } else {
        for (int k = 0; k <= exp10; k++) *o++ = k < nd ? digits[k] : '0';
        *o++ = '.';
        if (nd > exp10 + 1) {
            memcpy(o, digits + exp10 + 1, nd - exp10 - 1);
            o += nd - exp10 - 1;
        } else {
            *o++ = '0';
        }
        *o = 0;
    }
    return buf;
}

/* ------------------------------------------------------------------ a variable's value */

static void put(char **o, const char *end, const char *text)
{
    size_t n = strlen(text), room = (size_t)(end - *o);
    if (n >= room) n = room ? room - 1 : 0;
    memcpy(*o, text, n);
    *o += n;
    **o = 0;
}

static void put_scalar(char **o, const char *end, int type, double x)
{
    char t[NUM_TEXT];
    if (type == T_REAL) put(o, end, fmt_g9(t, x));
    else if (type == T_BOOLEAN) put(o, end, x != 0.0 ? "True" : "False");
    else {
        snprintf(t, sizeof t, "%.0f", x);
        put(o, end, t);
    }
}

static void put_value(char *buf, size_t n, const ModelData *d, const Group *G)
{
    char *o = buf, *end = buf + n;
    *o = 0;
    if (G->type == T_STRING) {
        const char *s = d->s[G->slot];
        const char *q = strchr(s, '\'') && !strchr(s, '"') ? "\"" : "'";
        put(&o, end, q);
        put(&o, end, s);
        put(&o, end, q);
        return;
    }
    const double *v = d->v + G->first;
    if (!G->rows) {
        put_scalar(&o, end, G->type, v[0]);
        return;
    }
    int rows = G->cols ? G->rows : 1, cols = G->cols ? G->cols : G->rows;
    if (G->cols) put(&o, end, "(");
    for (int i = 0; i < rows; i++) {
        put(&o, end, i ? ", (" : "(");
        for (int j = 0; j < cols; j++) {
            if (j) put(&o, end, ", ");
            put_scalar(&o, end, G->type, v[i * cols + j]);
        }
        put(&o, end, ")");
    }
    if (G->cols) put(&o, end, ")");
}

static const Group *group_at(int v)
{
    return (v >= 0 && v < N_VARS) ? &GROUPS[GROUP_OF[v]] : NULL;
}

/* r->error = head + valid formatted (both cut to the buffer) */
static int report(Report *r, const char *head, const char *valid, va_list ap)
{
    size_t n = strlen(head);
    if (n >= sizeof r->error) n = sizeof r->error - 1;
    memcpy(r->error, head, n);
    vsnprintf(r->error + n, sizeof r->error - n, valid, ap);
    return 1;
}

/* "<kind> NAME = VALUE is invalid: <rule>" + valid, for the variable at value reference v */
static int variable_error(Report *r, const ModelData *d, int v, const char *kind, const char *rule,
                          const char *valid, va_list ap)
{
    const Group *G = group_at(v);
    char value[MESSAGE_MAX / 2], head[MESSAGE_MAX];
    put_value(value, sizeof value, d, G);
    snprintf(head, sizeof head, "%s %s = %s is invalid: %s", kind, G->name, value, rule);
    return report(r, head, valid, ap);
}

int parameter_error(Report *r, const ModelData *d, int v, const char *valid, ...)
{
    va_list ap;
    va_start(ap, valid);
    variable_error(r, d, v, "parameter", "valid range is ", valid, ap);
    va_end(ap);
    return 1;
}

int input_error(Report *r, const ModelData *d, int v, const char *valid, ...)
{
    va_list ap;
    va_start(ap, valid);
    variable_error(r, d, v, "input", "must be ", valid, ap);
    va_end(ap);
    return 1;
}

int input_value_error(Report *r, const char *name, double value, const char *valid, ...)
{
    char t[NUM_TEXT], head[MESSAGE_MAX];
    snprintf(head, sizeof head, "input %s = %s is invalid: must be ", name, fmt_g9(t, value));
    va_list ap;
    va_start(ap, valid);
    report(r, head, valid, ap);
    va_end(ap);
    return 1;
}

int model_error(Report *r, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(r->error, sizeof r->error, fmt, ap);
    va_end(ap);
    return 1;
}

void model_event(Report *r, const char *fmt, ...)
{
    if (!r->event) return;
    char text[MESSAGE_MAX];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(text, sizeof text, fmt, ap);
    va_end(ap);
    r->event(r->context, text);
}
