/* A stand-in for Windows' bcryptprimitives.dll, for the tests under wine 8.0 only (which lacks
 * it): Rust's std (>= 1.78) imports ProcessPrng from it, which every Windows 10 has. Placed beside
 * the test host; never shipped. Forwards to RtlGenRandom (advapi32's SystemFunction036). */
#include <windows.h>

BOOLEAN WINAPI SystemFunction036(PVOID buffer, ULONG length);

__declspec(dllexport) BOOL WINAPI ProcessPrng(PBYTE data, SIZE_T length) {
    while (length > 0) {
        ULONG chunk = length > 0x10000000 ? 0x10000000 : (ULONG)length;
        if (!SystemFunction036(data, chunk)) return FALSE;
        data += chunk;
        length -= chunk;
    }
    return TRUE;
}
