// The artist's 6-point S-curve (engine::techniques::tonemap::s_curve): a quadratic Bézier toe
// (P0, P1, P2), a line P2 → P3 and a quadratic Bézier shoulder (P3, P4, P5), all control
// points placed on the CPU (P2, P3 on P1P4). x and y are display-linear, in [0, 1].
// CPU twin: CurveControls::eval.
#ifndef WHITEOUT_S_CURVE_GLSL
#define WHITEOUT_S_CURVE_GLSL

// t ∈ [0, 1] with x(t) = x, by the cancellation-free root −2c / (b + √(b² − 4ac)).
float s_curve_bezier_t(float x0, float x1, float x2, float x) {
    float a = x0 - 2.0 * x1 + x2;
    float b = 2.0 * (x1 - x0);
    float c = x0 - x;
    float den = b + sqrt(max(b * b - 4.0 * a * c, 0.0));
    return den > 0.0 ? clamp(-2.0 * c / den, 0.0, 1.0) : 0.0;
}

float s_curve_bezier_y(vec2 a, vec2 b, vec2 c, float x) {
    // de Casteljau (convex combinations), as the CPU twin.
    float t = s_curve_bezier_t(a.x, b.x, c.x, x);
    return mix(mix(a.y, b.y, t), mix(b.y, c.y, t), t);
}

// y(x) for the points p[0..5]; P0.y below P0.x and P5.y above P5.x.
float s_curve(vec2 p[6], float x) {
    if (!(x > p[0].x)) {
        return p[0].y; // also NaN
    }
    if (x >= p[5].x) {
        return p[5].y;
    }
    if (x <= p[2].x) {
        return s_curve_bezier_y(p[0], p[1], p[2], x);
    }
    if (x < p[3].x) {
        return p[2].y + (x - p[2].x) / (p[3].x - p[2].x) * (p[3].y - p[2].y);
    }
    return s_curve_bezier_y(p[3], p[4], p[5], x);
}

#endif
