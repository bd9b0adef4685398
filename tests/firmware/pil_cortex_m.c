/* The harness on a Cortex-M4F in QEMU (board mps2-an386): the vector table and reset (the FPU
 * enabled, .data copied, .bss cleared), output and exit through semihosting. QEMU does not count
 * cycles, so pil_cycles is 0 there. */
#include <stdint.h>

#include "pil_target.h"

extern int main(void);
extern uint32_t _estack, _sidata, _sdata, _edata, _sbss, _ebss;

static int semihost(int op, const void* arg) {
  register int r0 __asm__("r0") = op;
  register const void* r1 __asm__("r1") = arg;
  __asm__ volatile("bkpt 0xab" : "+r"(r0) : "r"(r1) : "memory");
  return r0;
}

void pil_init(void) {}

void pil_write(const char* text) { (void)semihost(0x04, text); /* SYS_WRITE0 */ }

uint32_t pil_cycles(void) { return 0u; }

void pil_exit(int code) {
  static uint32_t block[2];
  block[0] = 0x20026u; /* ADP_Stopped_ApplicationExit */
  block[1] = (uint32_t)code;
  (void)semihost(0x20, block); /* SYS_EXIT_EXTENDED */
  for (;;) {
  }
}

void Reset_Handler(void);
void Reset_Handler(void) {
  uint32_t* src = &_sidata;
  uint32_t* dst;
  *(volatile uint32_t*)0xE000ED88u |= (0xFu << 20); /* CPACR: CP10 and CP11 full access */
  __asm__ volatile("dsb\n isb");
  for (dst = &_sdata; dst < &_edata;) *dst++ = *src++;
  for (dst = &_sbss; dst < &_ebss;) *dst++ = 0u;
  pil_exit(main());
}

static void Fault_Handler(void) { pil_exit(99); }

__attribute__((section(".isr_vector"), used)) static void (*const kVectors[16])(void) = {
    (void (*)(void))(uintptr_t)&_estack, Reset_Handler, Fault_Handler, Fault_Handler, Fault_Handler, Fault_Handler,
    Fault_Handler, 0, 0, 0, 0, Fault_Handler, Fault_Handler, 0, Fault_Handler, Fault_Handler};
