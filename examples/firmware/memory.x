/* STM32F411xE (Nucleo-F411RE, "Black Pill"): change for your chip */
MEMORY
{
  FLASH : ORIGIN = 0x08000000, LENGTH = 512K
  RAM : ORIGIN = 0x20000000, LENGTH = 128K
}
