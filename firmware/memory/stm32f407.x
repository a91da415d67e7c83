/* STM32F407VGTx (STM32F407 Discovery): 1 MiB flash, 112 KiB SRAM1 + 16 KiB SRAM2 contiguous
 * at 0x2000_0000 (the 64 KiB CCM RAM at 0x1000_0000 is not used: DMA cannot reach it). */
MEMORY
{
  FLASH : ORIGIN = 0x08000000, LENGTH = 1024K
  RAM   : ORIGIN = 0x20000000, LENGTH = 128K
}
