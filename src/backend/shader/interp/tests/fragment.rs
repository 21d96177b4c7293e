//! Fragment runs: quads, derivatives, discard and helper lanes.

use super::fake::FakeRes;
use super::helpers::{fs, lanes_f, outf, quad_pos, run, FRAG_POS};
use crate::backend::shader::Invocations;

#[test]
fn derivatives_fine_coarse() {
    let p = fs(&format!(
        "@fragment fn main({FRAG_POS}, @location(0) v: f32) -> @location(0) vec4f {{
            return vec4f(dpdxFine(v), dpdyFine(v), dpdxCoarse(v) + 100.0 * dpdyCoarse(v), fwidth(v) + 1000.0 * dpdx(v));
        }}"
    ));
    // Quad values: TL 1, TR 3, BL 7, BR 15.
    let v = [1.0f32, 3.0, 7.0, 15.0];
    let inv = run(&p, 4, &[quad_pos(4), lanes_f(&v)]);
    let dxf = [2.0, 2.0, 8.0, 8.0];
    let dyf = [6.0, 12.0, 6.0, 12.0];
    for l in 0..4 {
        let fw = dxf[l] + dyf[l];
        assert_eq!(outf(&inv, 0, l), vec![dxf[l], dyf[l], 2.0 + 100.0 * 6.0, fw + 1000.0 * dxf[l]], "lane {l}");
    }
}

#[test]
fn discard_demotes_and_feeds_derivatives() {
    let p = fs(&format!(
        "@fragment fn main({FRAG_POS}, @location(0) v: f32) -> @location(0) vec4f {{
            var x = v;
            if v > 2.0 && v < 4.0 {{ discard; }}
            x = x * 2.0;
            return vec4f(dpdxFine(x), x, 0.0, 1.0);
        }}"
    ));
    assert!(p.may_discard);
    let v = [1.0f32, 3.0, 7.0, 15.0, 1.0, 1.0, 1.0, 3.0];
    let mut inv = Invocations { lanes: 8, ..Default::default() };
    let pos = quad_pos(8);
    for (s, vals) in [pos, lanes_f(&v)].iter().enumerate() {
        let comps = p.inputs[s].components as usize;
        let mut flat = vec![0; comps * 8];
        for (l, x) in vals.iter().enumerate() {
            for (c, &b) in x.iter().enumerate() {
                flat[c * 8 + l] = b;
            }
        }
        inv.inputs.push(flat);
    }
    p.run(&mut inv, &FakeRes::default());
    assert_eq!(inv.discarded, vec![false, true, false, false, false, false, false, true]);
    // Lane 1 was discarded but still doubled its x: lane 0's derivative is 6 - 2.
    assert_eq!(outf(&inv, 0, 0)[..2], [4.0, 2.0]);
    assert_eq!(outf(&inv, 0, 1)[..2], [4.0, 6.0]);
    // Lane 2 (a helper, were it outside the triangle) ran like the others.
    assert_eq!(outf(&inv, 0, 2)[..2], [16.0, 14.0]);
}

#[test]
fn derivative_in_divergent_flow_uses_inactive_lanes_values() {
    let p = fs(&format!(
        "@fragment fn main({FRAG_POS}, @location(0) v: f32) -> @location(0) vec4f {{
            var r = 0.0;
            let w = v * 3.0;
            if v < 5.0 {{ r = dpdxFine(w); }} else {{ r = -1.0; }}
            return vec4f(r, 0.0, 0.0, 1.0);
        }}"
    ));
    let inv = run(&p, 4, &[quad_pos(4), lanes_f(&[1.0, 9.0, 2.0, 4.0])]);
    assert_eq!(outf(&inv, 0, 0)[0], 24.0);
    assert_eq!(outf(&inv, 0, 1)[0], -1.0);
    assert_eq!(outf(&inv, 0, 2)[0], 6.0);
    assert_eq!(outf(&inv, 0, 3)[0], 6.0);
}
