/* STM32F405xG (e.g. STM32F405RGT6): 1 MiB flash, 128 KiB SRAM1+SRAM2 (contiguous). The
   64 KiB CCM RAM at 0x1000_0000 is not used (no DMA there; the server's statics fit). */
MEMORY
{
  FLASH : ORIGIN = 0x08000000, LENGTH = 1024K
  RAM   : ORIGIN = 0x20000000, LENGTH = 128K
}
