/* STM32F405RG: 1 MB flash, 128 KB main SRAM (the 64 KB CCM is not used). */
MEMORY
{
  FLASH : ORIGIN = 0x08000000, LENGTH = 1M
  RAM   : ORIGIN = 0x20000000, LENGTH = 128K
}
/* Keep at least 24 KB for the stack above .bss: fail the link otherwise. */
_stack_reserve = 24K;
ASSERT(ORIGIN(RAM) + LENGTH(RAM) - __ebss >= _stack_reserve, "Scarab does not fit: less than 24 KB of RAM left for the stack");
