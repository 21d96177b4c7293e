//! The entry point's interface slots.

use super::helpers::{fbits, fs, lanes_f, lanes_u, out, outf, run};
use crate::backend::shader::{Interpolation, IoBinding, ScalarKind};

#[test]
fn interface_slots_flattened() {
    let p = fs("
    struct In { @location(1) @interpolate(linear) a: vec2f, @builtin(front_facing) ff: bool, @location(0) @interpolate(flat) k: vec3u }
    struct Out { @location(0) c: vec4f, @builtin(frag_depth) d: f32, @builtin(sample_mask) m: u32 }
    @fragment fn main(@location(2) b: f32, i: In, @builtin(sample_mask) mi: u32) -> Out {
        var o: Out;
        o.c = vec4f(i.a, b, f32(i.k.z));
        o.d = select(0.25, 0.75, i.ff);
        o.m = mi & 5u;
        return o;
    }");
    assert!(p.writes_depth);
    assert!(!p.may_discard);
    let kinds: Vec<_> = p.inputs.iter().map(|s| (s.binding, s.kind, s.components, s.interpolation)).collect();
    assert_eq!(
        kinds,
        vec![
            (
                IoBinding::Location { location: 2, blend_src: None },
                ScalarKind::F32,
                1,
                Some(Interpolation::Perspective)
            ),
            (IoBinding::Location { location: 1, blend_src: None }, ScalarKind::F32, 2, Some(Interpolation::Linear)),
            (IoBinding::BuiltIn(naga::BuiltIn::FrontFacing), ScalarKind::Bool, 1, None),
            (IoBinding::Location { location: 0, blend_src: None }, ScalarKind::U32, 3, Some(Interpolation::Flat)),
            (IoBinding::BuiltIn(naga::BuiltIn::SampleMask), ScalarKind::U32, 1, None),
        ]
    );
    assert_eq!(p.outputs.len(), 3);
    assert_eq!(p.outputs[1].binding, IoBinding::BuiltIn(naga::BuiltIn::FragDepth));
    // Only the first four inputs given: sample_mask reads all ones.
    let inv =
        run(&p, 4, &[lanes_f(&[1.0; 4]), vec![fbits(&[2.0, 3.0]); 4], lanes_u(&[1, 0, 1, 0]), vec![vec![0, 0, 9]; 4]]);
    assert_eq!(outf(&inv, 0, 0), vec![2.0, 3.0, 1.0, 9.0]);
    assert_eq!(outf(&inv, 1, 0), vec![0.75]);
    assert_eq!(outf(&inv, 1, 1), vec![0.25]);
    assert_eq!(out(&inv, 2, 0), vec![5]);
}
