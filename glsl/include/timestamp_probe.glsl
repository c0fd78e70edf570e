// The probe's work: PROBE_STEPS dependent multiply-adds and a sine each, a constant count.
#define PROBE_STEPS 64

float probe_work(float seed) {
    float x = fract(seed * 0.618034);
    for (int k = 0; k < PROBE_STEPS; ++k) {
        x = fract(sin(x * 12.9898 + float(k)) * 43758.547);
    }
    return x;
}
