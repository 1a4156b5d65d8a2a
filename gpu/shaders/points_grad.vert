/// @file points_grad.vert  Evaluates vn_fractalGrad at one point per vertex; value and gradient are captured by transform feedback.
layout(location = 0) in dvec4 aPoint;
precise out double vValue;
precise out dvec4 vGrad;

void main()
{
    dvec4 g;
    vValue = vn_fractalGrad(aPoint, VN_DIMS, g);
    vGrad = g;
    gl_Position = vec4(0.0);
}
