//! Memory and buffers: reading a binding's bytes, masked copies between registers, stores into memory.

use super::lanes::{full, g};
use super::machine::Machine;
use crate::backend::shader::interp::compile::{Code, Global, R};
use crate::backend::shader::Resources;

pub(super) fn rd(bytes: &[u8], off: u32) -> u32 {
    let o = off as usize;
    match bytes.get(o..o + 4) {
        Some(b) => u32::from_le_bytes([b[0], b[1], b[2], b[3]]),
        None => 0,
    }
}

pub(super) fn buffer<'r>(code: &Code, res: &'r dyn Resources, global: u32) -> &'r [u8] {
    match code.globals.get(global as usize) {
        Some(&Global::Buffer { group, binding }) => res.buffer(group, binding).unwrap_or(&[]),
        _ => &[],
    }
}

impl Machine<'_> {
    pub(super) fn masked_copy(&mut self, from: usize, to: usize, active: u128) {
        if from == to || from >= self.regs.len() || to >= self.regs.len() {
            return;
        }
        // Both registers borrowed in place (copying one out would move 512 bytes a statement).
        let (src, dst) = if from < to {
            let (a, b) = self.regs.split_at_mut(to);
            (&a[from], &mut b[0])
        } else {
            let (a, b) = self.regs.split_at_mut(from);
            (&b[0], &mut a[to])
        };
        let n = self.n.min(src.len());
        let active = active & full(self.n);
        if active == full(n) {
            dst[..n].copy_from_slice(&src[..n]);
            return;
        }
        for (l, (d, &s)) in dst[..n].iter_mut().zip(&src[..n]).enumerate() {
            if active >> l & 1 != 0 {
                *d = s;
            }
        }
    }

    pub(super) fn store(&mut self, ptr: R, value: R, active: u128) {
        let p = *g(self.regs, ptr.off as usize);
        let n = self.n;
        let active = active & full(n);
        let uniform = p[..n].iter().all(|&a| a == p[0]);
        for c in 0..value.comps {
            let v = g(self.regs, (value.off + c) as usize);
            if uniform {
                let Some(dst) = self.mem.get_mut(p[0].wrapping_add(c) as usize) else { continue };
                if active == full(n) {
                    dst[..n].copy_from_slice(&v[..n]);
                } else {
                    let mut m = active;
                    while m != 0 {
                        let l = m.trailing_zeros() as usize;
                        m &= m - 1;
                        dst[l] = v[l];
                    }
                }
            } else {
                let mut m = active;
                while m != 0 {
                    let l = m.trailing_zeros() as usize;
                    m &= m - 1;
                    if let Some(dst) = self.mem.get_mut(p[l].wrapping_add(c) as usize) {
                        dst[l] = v[l];
                    }
                }
            }
        }
    }
}
