// The carving kernel for any CPU (baseline instruction set).
#define HULLCAP_CARVE_ISA portable
#define HULLCAP_CARVE_AVX2 0
#include "actors/carving/carve_kernel.inl"
