/* QEMU mps2-an386 (Cortex-M4F): 4 MB of code memory and 4 MB of SRAM. */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 4M
  RAM   : ORIGIN = 0x20000000, LENGTH = 4M
}
