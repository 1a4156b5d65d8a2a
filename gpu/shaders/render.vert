/// @file render.vert  Draws the displaced mesh: world position and normal to the fragment stage.
layout(location = 0) in vec3 aPos;
layout(location = 1) in vec3 aNormal;
layout(location = 2) in float aValue;
uniform mat4 uViewProj;
out vec3 vNormal;
out float vShade;

void main()
{
    vNormal = aNormal;
    vShade = aValue;
    gl_Position = uViewProj * vec4(aPos, 1.0);
}
