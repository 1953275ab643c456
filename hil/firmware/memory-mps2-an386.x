/* QEMU mps2-an386 (Cortex-M4): 4 MiB code memory at 0x0, 4 MiB SRAM at 0x20000000 (ARCHITECTURE 9).
   The weights stay in FLASH; the report checks that data + bss + peak stack stay within 64 KiB. */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 4M
  RAM   : ORIGIN = 0x20000000, LENGTH = 4M
}
