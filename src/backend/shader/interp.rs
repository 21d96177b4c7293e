//! The lane interpreter: runs a vertex or fragment entry point's naga IR over up to `LANES` (128) lanes at
//! once (SIMT), deterministically.
//!
//! # Execution model
//!
//! Every value is structure-of-arrays: each scalar component of an expression's value is one register,
//! an array of `LANES` (128) 32-bit patterns (f32 as bits, bool as 0 or 1). Since WGSL has no recursion, every
//! expression of every function, every argument, result, local and private variable has a register or
//! memory slot fixed when the program is made (`compile`); a run only executes. An `Emit` evaluates its
//! expressions for all lanes of the run, active or not (inactive lanes compute values nobody reads,
//! except a derivative in non-uniform control flow, which WGSL leaves indeterminate). Control flow keeps a
//! per-lane mask: `if` runs each branch with its lanes, loops iterate while any lane is active, `break`,
//! `continue` and `return` take lanes out of the mask until their construct ends, and only stores and
//! returns look at the mask. `discard` demotes: the lane is recorded in `Invocations::discarded` and keeps
//! running (for its quad's derivatives). Helper lanes run exactly like the others.
//!
//! A run of more than `LANES` (128) lanes is split into chunks of `LANES` (128) (a multiple of 4, so quads stay
//! whole).
//!
//! # Evaluation order (for docs/DESIGN.md)
//!
//! All f32 arithmetic is IEEE binary32 with round-to-nearest-even, in the IR's order, never reassociated
//! nor contracted (only `fma` fuses, through `math::fma`). Where WGSL leaves a formula's order open:
//!
//! - `dot(a, b)` = `((a.x*b.x + a.y*b.y) + a.z*b.z) + a.w*b.w` (left to right); integer dot wraps.
//! - `length(v)` = `sqrt(dot(v, v))`; scalar `length(x)` = `sqrt(x*x)`; `distance(a, b)` = `length(a - b)`.
//! - `normalize(v)` = `v * (1.0 / sqrt(dot(v, v)))`: one reciprocal, then a multiply per component.
//! - `reflect(e1, e2)` = `e1 - (2.0 * dot(e2, e1)) * e2`.
//! - `refract(e1, e2, eta)`: `d = dot(e2, e1)`, `k = 1.0 - (eta*eta) * (1.0 - d*d)`; `k < 0` gives 0, else
//!   `(eta*e1) - ((eta*d) + sqrt(k)) * e2`.
//! - `faceForward(e1, e2, e3)` = `dot(e2, e3) < 0 ? e1 : -e1`.
//! - `cross(a, b)` = `(a.y*b.z - a.z*b.y, a.z*b.x - a.x*b.z, a.x*b.y - a.y*b.x)`.
//! - `mix(a, b, t)` = `a*(1.0 - t) + b*t`.
//! - `clamp(x, lo, hi)` = `min(max(x, lo), hi)`. f32 `min`/`max`: a NaN operand gives the other operand;
//!   `min(-0, +0)` = -0 and `max(-0, +0)` = +0.
//! - `sqrt` is IEEE (correctly rounded); `floor`, `ceil`, `trunc`, `abs` are exact.
//! - `m * v` (matrix C columns × vector) = `((m[0]*v.x + m[1]*v.y) + m[2]*v.z) + m[3]*v.w`, i.e. row `r`
//!   sums `m[c][r]*v[c]` over columns left to right; `v * m` gives `dot(v, m[c])` per column; `a * b`
//!   (matrices) is `a * b[c]` per column of `b`. `m * s`, `m + m`, `m - m` are per component.
//! - `determinant`: 2×2 `m00*m11 - m10*m01`; 3×3 expands along column 0:
//!   `m00*(m11*m22 - m21*m12) - m10*(m01*m22 - m21*m02) + m20*(m01*m12 - m11*m02)`; 4×4 expands along
//!   column 0 with 3×3 minors the same way (`mCR`: column C, row R; rows are the minors' rows, in order).
//! - f32 `x % y` = `x - y * trunc(x / y)`.
//! - Integer `+ - *` wrap; `x / 0` = x, `i32::MIN / -1` = `i32::MIN`; `x % 0` = 0, `i32::MIN % -1` = 0;
//!   shift amounts are taken mod 32; `>>` is arithmetic for i32.
//! - f32 → i32 truncates and clamps to `[-2^31, 2^31 - 128]`, f32 → u32 to `[0, 2^32 - 256]` (the largest
//!   f32 values below the integer limits, as WGSL says); NaN gives 0.
//! - Derivatives: within the quad (lanes 0 top-left, 1 top-right, 2 bottom-left, 3 bottom-right). Fine
//!   `dpdx` = right - left of the lane's row, fine `dpdy` = bottom - top of its column; coarse uses the top
//!   row (`v1 - v0`) and the left column (`v2 - v0`) for all four lanes. Plain `dpdx`/`dpdy`/`fwidth` are
//!   fine. `fwidth` = `abs(dpdx) + abs(dpdy)` with the same control.
//! - Runtime indices are clamped into bounds (a negative i32 index gives 0); a runtime-sized array's length
//!   is `(binding size - array offset) / stride`, and reading past a binding's end gives zeros.
//! - A loop that runs more than [`MAX_LOOP_ITERATIONS`] iterations in one execution is left (its lanes
//!   continue after it), so a shader that never ends cannot hang the renderer.

mod compile;
mod exec;
#[cfg(test)]
mod tests;

use std::sync::Arc;

/// The lanes one chunk of a run holds.
use super::{Invocations, IoBinding, Module, Program, Resources};

/// The most iterations one execution of a loop may run (see the module documentation).
pub(crate) const MAX_LOOP_ITERATIONS: u32 = 1 << 20;

/// Per-program data of the interpreter, made once by [`Program::new`].
pub(crate) struct State {
    /// The module after `process_overrides` (no overrides left), and what the compiler made of it.
    code: compile::Code,
}

impl std::fmt::Debug for State {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("State").field("registers", &self.code.nregs).field("memory", &self.code.nmem).finish()
    }
}

impl Program {
    /// Finds `entry_point` (or the module's only entry point of `stage`), applies the pipeline's
    /// override constants, and flattens its interface into slots.
    pub(crate) fn new(
        module: Arc<Module>,
        stage: naga::ShaderStage,
        entry_point: Option<&str>,
        constants: &[(String, f64)],
    ) -> Result<Program, String> {
        let eps = &module.module.entry_points;
        let entry = match entry_point {
            Some(name) => eps
                .iter()
                .position(|ep| ep.stage == stage && ep.name == name)
                .ok_or_else(|| format!("skyrast: no {stage:?} entry point named `{name}` in the module"))?,
            None => {
                let mut of_stage = eps.iter().enumerate().filter(|(_, ep)| ep.stage == stage);
                match (of_stage.next(), of_stage.next()) {
                    (Some((i, _)), None) => i,
                    (None, _) => return Err(format!("skyrast: the module has no {stage:?} entry point")),
                    (Some(_), Some(_)) => {
                        return Err(format!(
                            "skyrast: the module has several {stage:?} entry points; the pipeline must name one"
                        ))
                    }
                }
            }
        };
        if !matches!(stage, naga::ShaderStage::Vertex | naga::ShaderStage::Fragment) {
            return Err(format!("skyrast: {stage:?} shaders are not supported (only vertex and fragment)"));
        }
        let name = eps[entry].name.clone();
        let mut pipeline_constants = naga::back::PipelineConstants::default();
        for (key, value) in constants {
            pipeline_constants.insert(key.clone(), *value);
        }
        let (processed, info) = naga::back::pipeline_constants::process_overrides(
            &module.module,
            &module.info,
            Some((stage, &name)),
            &pipeline_constants,
        )
        .map_err(|e| format!("skyrast: pipeline constants of `{name}`: {e}"))?;
        let (processed, info) = (processed.into_owned(), info.into_owned());
        let ep = processed
            .entry_points
            .iter()
            .position(|ep| ep.stage == stage && ep.name == name)
            .ok_or_else(|| format!("skyrast: entry point `{name}` lost by override processing"))?;
        let code = compile::Code::new(processed, info, ep)?;
        let inputs = code.inputs.iter().map(|s| s.slot).collect();
        let outputs = code.outputs.iter().map(|s| s.slot).collect();
        let writes_depth =
            code.outputs.iter().any(|s| matches!(s.slot.binding, IoBinding::BuiltIn(naga::BuiltIn::FragDepth)));
        let may_discard = code.may_discard;
        Ok(Program { module, entry, inputs, outputs, writes_depth, may_discard, state: State { code } })
    }

    /// Runs `inv.lanes` invocations; deterministic, never panics.
    pub(crate) fn run(&self, inv: &mut Invocations, resources: &dyn Resources) {
        exec::run(&self.state.code, inv, resources);
    }
}
