/* STM32F405RG: 1 MB flash, 128 KB main SRAM (the 64 KB CCM is not used). */
MEMORY
{
  FLASH : ORIGIN = 0x08000000, LENGTH = 1M
  RAM   : ORIGIN = 0x20000000, LENGTH = 128K
}
/* Keep at least 40 KB for the stack above .bss (a field plan measured 31 KB): fail the link otherwise. */
_stack_reserve = 40K;
ASSERT(ORIGIN(RAM) + LENGTH(RAM) - __ebss >= _stack_reserve, "Scarab does not fit: less than 40 KB of RAM left for the stack");
