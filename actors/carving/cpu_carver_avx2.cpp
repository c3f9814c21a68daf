// The carving kernel with AVX2 and FMA (this file is compiled with -mavx2
// -mfma on x86-64; cpu_carver.cpp calls it only where the CPU has both).
#define HULLCAP_CARVE_ISA avx2
#define HULLCAP_CARVE_AVX2 1
#include "actors/carving/carve_kernel.inl"
