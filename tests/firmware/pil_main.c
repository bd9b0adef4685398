/* Processor in the loop: the exported wheel loops closed around the identified motor models on
 * the microcontroller itself. pil_config.h (written by the host test) gives the motors' discrete
 * models w[k+1] = a w[k] + b V[k] (the exact zero-order-hold form of K / (tau s + 1)), the number
 * of ticks and the reference levels. Each tick prints one line: the tick, then per motor the
 * reference, the measured speed and the voltage as the 8 hex digits of their bits (float) or of
 * their Q16.16 value, so that the host replays exactly what the loop saw. The last line gives the
 * cycles of one tick of every motor (where the target counts them), then "end". */
#include <stdint.h>

#include "omnitune_wheel_loop.h"
#include "pil_config.h"
#include "pil_target.h"

static char hex_digit(unsigned v) { return (char)(v < 10 ? '0' + v : 'a' + v - 10); }

static char* put_hex(char* p, uint32_t bits) {
  int shift;
  for (shift = 28; shift >= 0; shift -= 4) *p++ = hex_digit((unsigned)(bits >> shift) & 0xFu);
  return p;
}

static char* put_uint(char* p, uint32_t v) {
  char tmp[10];
  int n = 0;
  do {
    tmp[n++] = (char)('0' + v % 10u);
    v /= 10u;
  } while (v != 0u);
  while (n > 0) *p++ = tmp[--n];
  return p;
}

#if defined(PIL_FIXED_POINT)
typedef omnitune_q16 value_t;
static uint32_t bits_of(value_t v) { return (uint32_t)v; }
static value_t from_float(float x) { return OMNITUNE_Q16(x); }
static float to_float(value_t v) { return (float)v / 65536.0f; }
#else
typedef float value_t;
static uint32_t bits_of(value_t v) {
  union {
    float f;
    uint32_t u;
  } x;
  x.f = v;
  return x.u;
}
static value_t from_float(float x) { return x; }
static float to_float(value_t v) { return v; }
#endif

/* The reference of motor m at tick k: a step up, a ramp down through zero, zero (the integral
 * reset), and a step large enough to saturate the voltage for a while. */
static float reference(int m, uint32_t k) {
  const uint32_t q = PIL_TICKS / 4u;
  const float top = pil_w_max[m];
  if (k < q) return 0.4f * top;
  if (k < 2u * q) return 0.4f * top - 0.8f * top * (float)(k - q) / (float)q;
  if (k < 3u * q) return 0.0f;
  return 0.9f * top;
}

int main(void) {
  static omnitune_wheel_loop loop;
  float w[OMNITUNE_MOTORS];
  char line[16 + OMNITUNE_MOTORS * 27];
  uint32_t k, worst = 0u, total = 0u;
  int m;
  pil_init();
  omnitune_wheel_loop_init(&loop);
  for (m = 0; m < OMNITUNE_MOTORS; ++m) w[m] = 0.0f;
  for (k = 0; k < PIL_TICKS; ++k) {
    value_t ref[OMNITUNE_MOTORS], meas[OMNITUNE_MOTORS], volt[OMNITUNE_MOTORS];
    uint32_t start, cycles;
    char* p = line;
    for (m = 0; m < OMNITUNE_MOTORS; ++m) {
      ref[m] = from_float(reference(m, k));
      meas[m] = from_float(w[m]);
    }
    start = pil_cycles();
    for (m = 0; m < OMNITUNE_MOTORS; ++m) volt[m] = omnitune_wheel_loop_step(&loop, m, ref[m], meas[m]);
    cycles = pil_cycles() - start;
    if (cycles > worst) worst = cycles;
    total += cycles;
    for (m = 0; m < OMNITUNE_MOTORS; ++m) w[m] = pil_a[m] * w[m] + pil_b[m] * to_float(volt[m]);
    p = put_uint(p, k);
    for (m = 0; m < OMNITUNE_MOTORS; ++m) {
      *p++ = ' ';
      p = put_hex(p, bits_of(ref[m]));
      *p++ = ' ';
      p = put_hex(p, bits_of(meas[m]));
      *p++ = ' ';
      p = put_hex(p, bits_of(volt[m]));
    }
    *p++ = '\n';
    *p = '\0';
    pil_write(line);
  }
  {
    char* p = line;
    const char* head = "cycles ";
    while (*head) *p++ = *head++;
    p = put_uint(p, worst);
    *p++ = ' ';
    p = put_uint(p, total / PIL_TICKS);
    *p++ = '\n';
    *p = '\0';
    pil_write(line);
    pil_write("end\n");
  }
  pil_exit(0);
  return 0;
}
