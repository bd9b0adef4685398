/* What the processor-in-the-loop harness needs of a target: start-up, a line of output, a cycle
 * counter (0 where the target has none that the simulator counts) and the end of the run. */
#ifndef PIL_TARGET_H_
#define PIL_TARGET_H_
#include <stdint.h>
void pil_init(void);
void pil_write(const char* text);
uint32_t pil_cycles(void);
void pil_exit(int code);
#endif
