/* STM32F405 (QEMU netduinoplus2, a real part's memory map): 1 MiB flash at 0x08000000 (aliased at 0
   for boot), 128 KiB SRAM at 0x20000000; the 64 KiB CCM at 0x10000000 is left unused (no DMA reaches
   it, but nothing here needs it). The weights stay in FLASH, and the image must fit in it. */
MEMORY
{
  FLASH : ORIGIN = 0x08000000, LENGTH = 1M
  RAM   : ORIGIN = 0x20000000, LENGTH = 128K
}
