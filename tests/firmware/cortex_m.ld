/* mps2-an386: code in the SSRAM at 0x0, data in the SSRAM at 0x20000000. */
MEMORY {
  CODE (rx) : ORIGIN = 0x00000000, LENGTH = 4M
  DATA (rwx) : ORIGIN = 0x20000000, LENGTH = 4M
}
_estack = ORIGIN(DATA) + LENGTH(DATA);
SECTIONS {
  .text : { KEEP(*(.isr_vector)) *(.text*) *(.rodata*) } > CODE
  .ARM.exidx : { *(.ARM.exidx*) } > CODE
  _sidata = LOADADDR(.data);
  .data : { _sdata = .; *(.data*) _edata = .; } > DATA AT > CODE
  .bss : { _sbss = .; *(.bss*) *(COMMON) _ebss = .; } > DATA
}
