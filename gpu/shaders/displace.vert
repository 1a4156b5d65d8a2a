/// @file displace.vert  Vertex-texture displacement: p' = p + n * amplitude * fbm(p scale + offset, time + offset_w), captured by transform feedback.
//
// With VN_MODE 1 the fBm comes from the noise texture sampled here, in the vertex stage (Olano 2005's
// "noise from textures"); with VN_MODE 0 it is computed.  The noise point is dvec3(p) * scale +
// offset in double (and w = time + offset_w in 4D), the arithmetic of volumes' Displacement::at
// and of the CPU reference in gpu/src/crosscheck.cpp.
layout(location = 0) in vec3 aPos;
layout(location = 1) in vec3 aNormal;
uniform double uScale;
uniform double uTime;
uniform dvec4 uOffset;
uniform float uAmplitude;
precise out double vValue;
precise out vec3 vDisplaced;

void main()
{
    dvec4 q = dvec4(dvec3(aPos) * uScale + uOffset.xyz, uTime + uOffset.w);
    double v = vn_fractal(q, VN_DIMS);
    vValue = v;
    vDisplaced = aPos + aNormal * (uAmplitude * float(v));
    gl_Position = vec4(vDisplaced, 1.0);
}
