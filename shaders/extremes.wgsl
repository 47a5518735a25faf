// extremes.wgsl: mirrors the numerical half of src/extremes.rs (parabola_vertex,
// parabola_at; GOLDEN, MAX_PROBES_PER_CANDIDATE, MAX_PROBES_PER_STEP come from it generated).
// The phases that use them, the candidates and the located extrema of a step, are
// simulate.wgsl's `sim_locate_extremes` (src/simulate/record.rs extremes_of_step).

// parabola_vertex: the vertex of the parabola through (a, fa), (b, fb), (c, fc); `ok` false
// when the three are on a line or the points coincide (the Rust's None)
struct Vertex {
    ok: bool,
    t: Real,
}

fn parabola_vertex(a: vec2<Real>, b: vec2<Real>, c: vec2<Real>) -> Vertex {
    let p = (b.x - a.x) * (b.y - c.y);
    let q = (b.x - c.x) * (b.y - a.y);
    let den = Real(2.0) * (p - q);
    if den == Real(0.0) || !is_finite(den) {
        return Vertex(false, Real(0.0));
    }
    let v = b.x - ((b.x - a.x) * p - (b.x - c.x) * q) / den;
    return Vertex(is_finite(v), v);
}

// the value at t of the parabola through a, b, c (Lagrange)
fn parabola_at(a: vec2<Real>, b: vec2<Real>, c: vec2<Real>, t: Real) -> Real {
    return a.y * (t - b.x) * (t - c.x) / ((a.x - b.x) * (a.x - c.x))
        + b.y * (t - a.x) * (t - c.x) / ((b.x - a.x) * (b.x - c.x))
        + c.y * (t - a.x) * (t - b.x) / ((c.x - a.x) * (c.x - b.x));
}
