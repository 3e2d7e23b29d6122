/* QEMU mps2-an386 (Cortex-M4F): code in the 4 MB at 0x0, data in the 4 MB at 0x2000_0000. */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 4M
  RAM : ORIGIN = 0x20000000, LENGTH = 4M
}
