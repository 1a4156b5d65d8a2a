/// @file points.vert  Evaluates vn_fractal at one point per vertex; the value is captured by transform feedback.
layout(location = 0) in dvec4 aPoint;
precise out double vValue;

void main()
{
    vValue = vn_fractal(aPoint, VN_DIMS);
    gl_Position = vec4(0.0);
}
