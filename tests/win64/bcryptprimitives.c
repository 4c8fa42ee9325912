/* Test-only stand-in for Windows' bcryptprimitives.dll, which Wine 8 lacks and
 * Rust's std imports (ProcessPrng, its source of random bytes for HashMap
 * seeds). Written over advapi32's RtlGenRandom (SystemFunction036). Real
 * Windows (8 and later) has the DLL; it is never shipped in an FMU. */
#include <windows.h>

BOOLEAN WINAPI SystemFunction036(PVOID buffer, ULONG length);

BOOL WINAPI ProcessPrng(PBYTE data, SIZE_T len) {
    while (len > 0) {
        ULONG chunk = len > 0x40000000 ? 0x40000000 : (ULONG)len;
        if (!SystemFunction036(data, chunk)) return FALSE;
        data += chunk;
        len -= chunk;
    }
    return TRUE;
}
