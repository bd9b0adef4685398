/* The harness on an ATmega2560 in simavr: output on UART0, cycles from Timer1 at the CPU clock,
 * the end of the run as sleep with interrupts off (simavr then stops). */
#include <avr/interrupt.h>
#include <avr/io.h>
#include <avr/sleep.h>

#include "pil_target.h"

static uint32_t high;     /* Timer1 overflows counted by hand (no interrupts) */
static uint16_t last;

void pil_init(void) {
  UCSR0B = (uint8_t)(1 << TXEN0);
  TCCR1A = 0;
  TCCR1B = (uint8_t)(1 << CS10); /* clk/1 */
  last = TCNT1;
}

void pil_write(const char* text) {
  while (*text) {
    while (!(UCSR0A & (1 << UDRE0))) {
    }
    UDR0 = (uint8_t)*text++;
  }
}

uint32_t pil_cycles(void) {
  const uint16_t now = TCNT1;
  if (now < last) high += 0x10000ul;
  last = now;
  return high + now;
}

void pil_exit(int code) {
  (void)code;
  cli();
  sleep_enable();
  sleep_cpu();
  for (;;) {
  }
}
