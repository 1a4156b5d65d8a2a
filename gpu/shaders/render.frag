/// @file render.frag  Lambert plus ambient light, tinted by the noise value.
in vec3 vNormal;
in float vShade;
uniform vec3 uLightDir;
out vec4 oColor;

void main()
{
    vec3 n = normalize(vNormal);
    float diffuse = max(dot(n, normalize(uLightDir)), 0.0);
    vec3 base = mix(vec3(0.35, 0.45, 0.75), vec3(0.95, 0.85, 0.6), clamp(0.5 + vShade, 0.0, 1.0));
    oColor = vec4(base * (0.2 + 0.8 * diffuse), 1.0);
}
