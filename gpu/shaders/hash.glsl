/// @file hash.glsl  GLSL twin of noise/include/voxnoise/noise/hash.h: the permutations P and the chained hash.
//
// VN_PERM (set by gpu/src/gpu_noise.cpp from the hash registry, HashInfo::glsl) names the twin
// that is P, and VN_RING its ring (HashInfo::ring, as a double).  All arithmetic is uint32,
// which wraps exactly as the C++ does (GLSL 4.50, section 5.9: uint overflow wraps).

// Olano 2005, section 3: square and mod with the Blum-Blum-Shub modulus 61.
uint vn_permBbs61(uint k)
{
    uint m = k % 61u;
    return (m * m) % 61u;
}

// McEwan, Sheets, Gustavson, Richardson (JGT 2012): (34 k + 10) k mod 289.
uint vn_permPerm289(uint k)
{
    uint m = k % 289u;
    return ((34u * m + 10u) * m) % 289u;
}

// Jarzynski & Olano (JCGT 2020), PCG RXS-M-XS, top 16 bits (range 65536, spec "Modified noise").
uint vn_permPcg(uint v)
{
    uint state = v * 747796405u + 2891336453u;
    uint word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
    return ((word >> 22u) ^ word) >> 16u;
}

uint vn_perm(uint k) { return VN_PERM(k); }

// H_n with the last axis innermost: H4(X,Y,Z,W) = P(X + P(Y + P(Z + P(W)))) (hash.h chainHash).
uint vn_chainHash(uint k[4], int n)
{
    uint h = vn_perm(k[n - 1]);
    for (int a = n - 2; a >= 0; --a) h = vn_perm(k[a] + h);
    return h;
}
