/*
 * Cost of the fx and kin functions on the Cortex-M4: each function runs on
 * 64 pseudo-random inputs between two calls of mark(); run on qemu
 * mps2-an386 one instruction per translation block with the exec log, the
 * log lines between the marks are the instructions executed.
 * measure_fx_cost.py runs it and prints instructions per call, the empty
 * loop subtracted. `make measure-fx-cost`.
 */
#include <stdint.h>

#include "fx.h"
#include "kin.h"

#define N 64

volatile fx_t sink;

/* The marks the log is cut at; the id is only there to keep the calls apart. */
__attribute__((noinline)) void mark(int id)
{
    __asm__ volatile("" ::"r"(id));
}

static uint32_t st = 1u;

static int32_t rnd(void)
{
    st ^= st << 13;
    st ^= st >> 17;
    st ^= st << 5;
    return (int32_t)st >> (st & 15u);
}

#define RUN(id, expr)                 \
    mark(id);                         \
    for (int i = 0; i < N; i++) {     \
        sink = (expr);                \
    }                                 \
    mark(100 + (id));

int main(void)
{
    static int32_t a[N];
    static int32_t b[N];
    for (int i = 0; i < N; i++) {
        a[i] = rnd();
        b[i] = rnd();
    }
    kin_params_t p;
    kin_t k;
    kin_default_params(&p);
    (void)kin_init(&k, &p);
    fx_t w[KIN_NUM_WHEELS];

    /* The order is the one measure_fx_cost.py names. */
    RUN(0, a[i])
    RUN(1, fx_add(a[i], b[i]))
    RUN(2, fx_mul(a[i], b[i]))
    RUN(3, fx_div(a[i], b[i]))
    RUN(4, fx_sqrt(a[i] & 0x7FFFFFFF))
    RUN(5, fx_hypot(a[i], b[i]))
    RUN(6, fx_sin(a[i]))
    RUN(7, fx_cos(a[i]))
    mark(8);
    for (int i = 0; i < N; i++) {
        fx_t s;
        fx_t c;
        fx_sincos(a[i], &s, &c);
        sink = s;
        sink = c;
    }
    mark(108);
    RUN(9, fx_atan2(a[i], b[i]))
    RUN(10, fx_exp(a[i] >> 4))
    RUN(11, fx_sigmoid(a[i] >> 4))
    RUN(12, fx_wrap_angle(a[i]))
    mark(13);
    for (int i = 0; i < N; i++) {
        (void)kin_inverse(&k, a[i] >> 12, b[i] >> 12, a[i] >> 13, w);
        sink = w[0];
    }
    mark(113);
    mark(14);
    for (int i = 0; i < N; i++) {
        fx_t x;
        fx_t y;
        fx_t z;
        w[0] = a[i] >> 8;
        w[1] = b[i] >> 8;
        w[2] = w[0];
        w[3] = w[1];
        (void)kin_forward(&k, w, &x, &y, &z);
        sink = x;
    }
    mark(114);
    mark(15);
    (void)kin_init(&k, &p);
    mark(115);
    return 0;
}
