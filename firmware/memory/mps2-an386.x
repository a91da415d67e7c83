/* QEMU mps2-an386 (Cortex-M4F): 4 MiB of code memory at 0x0 and 4 MiB of SRAM at 0x2000_0000.
 * RAM is given the STM32F407's 128 KiB so the stack-painting figure and any RAM overflow match
 * the real board; flash is the full 4 MiB because the replayed sensor sequence is embedded. */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 4096K
  RAM   : ORIGIN = 0x20000000, LENGTH = 128K
}
