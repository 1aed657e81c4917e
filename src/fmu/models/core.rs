//! What the models share: loading the controller file, a linear system affine in the
//! temperature (per grid cell for a gridded controller) stepped by exact zero-order hold
//! ([`AffineCore`]), and the watch on the temperature rate ([`RateWatch`]).

use nalgebra::DVector;

use crate::controller::ControllerFile;
use crate::fmu::model::{state_bytes, ModelError, Phase, Resources, SetReport};
use crate::fmu::variables::{VarType, VariableStore};
use crate::sim::{PiecewiseAffine, PiecewiseZoh, ScheduledController, ZohTolerance};

use super::T_RANGE;

/// Parse the controller file and build the scheduled controller; refuse a controller not
/// scheduled on [`T_RANGE`].
pub fn load_controller(
    res: &Resources<'_>,
) -> Result<(ControllerFile, ScheduledController), ModelError> {
    let path = res.controller_path.display();
    let text = std::str::from_utf8(res.controller_bytes)
        .map_err(|_| ModelError::Failed(format!("{path} is not UTF-8")))?;
    let file = ControllerFile::from_json(text)
        .map_err(|e| ModelError::Failed(format!("invalid controller file {path}: {e}")))?;
    let controller = ScheduledController::from_file(&file)
        .map_err(|e| ModelError::Failed(format!("unusable controller: {e}")))?;
    if (controller.t_lo, controller.t_hi) != T_RANGE {
        return Err(ModelError::Failed(format!(
            "the controller is scheduled on [{}, {}] but the FMU's temperature input covers [{}, {}] degF",
            controller.t_lo, controller.t_hi, T_RANGE.0, T_RANGE.1
        )));
    }
    Ok((file, controller))
}

struct Built {
    sys: PiecewiseAffine,
    prop: PiecewiseZoh,
}

/// A system `x' = A(T) x + B(T) w`, `y = C(T) x + D(T) w`, affine in T on each cell of the
/// controller's grid (one cell for a box controller), with its propagator (rebuilt when
/// marked dirty), the continuous state and scratch buffers.
pub struct AffineCore {
    built: Option<Built>,
    dirty: bool,
    /// The continuous state.
    x: Vec<f64>,
    scratch: DVector<f64>,
    w: Vec<f64>,
}

impl AffineCore {
    /// `nx` states, `nw` inputs besides T.
    pub fn new(nx: usize, nw: usize) -> Self {
        AffineCore {
            built: None,
            dirty: true,
            x: vec![0.0; nx],
            scratch: DVector::zeros(nx),
            w: vec![0.0; nw],
        }
    }

    /// The system must be rebuilt before its next use (a parameter changed).
    pub fn mark_dirty(&mut self) {
        self.dirty = true;
    }

    /// Whether the system is built and current (no rebuild needed): the models check it
    /// before assembling what a rebuild would need, since they ask every step.
    pub fn is_current(&self) -> bool {
        self.built.is_some() && !self.dirty
    }

    /// Build the system with `build` unless it is built and clean.
    pub fn ensure(
        &mut self,
        build: impl FnOnce() -> crate::Result<PiecewiseAffine>,
    ) -> Result<(), ModelError> {
        if self.is_current() {
            return Ok(());
        }
        let sys = build().map_err(|e| ModelError::Failed(format!("building the model: {e}")))?;
        if (sys.breaks[0], sys.breaks[sys.breaks.len() - 1]) != T_RANGE {
            return Err(ModelError::Failed(format!(
                "the model covers [{}, {}] degF, the temperature input [{}, {}]",
                sys.breaks[0],
                sys.breaks[sys.breaks.len() - 1],
                T_RANGE.0,
                T_RANGE.1
            )));
        }
        let prop = PiecewiseZoh::new(&sys, ZohTolerance::default())
            .map_err(|e| ModelError::Failed(format!("building the propagator: {e}")))?;
        self.built = Some(Built { sys, prop });
        self.dirty = false;
        Ok(())
    }

    fn load(&mut self, w: &[f64]) {
        self.w.copy_from_slice(w);
        self.scratch.as_mut_slice().copy_from_slice(&self.x);
    }

    /// Output `row` alone at temperature `t` and inputs `w` (the system must be built): a
    /// host that reads one output per step pays for one row, not the whole output map.
    pub fn output(&self, t: f64, w: &[f64], row: usize) -> f64 {
        let b = self.built.as_ref().expect("system built");
        b.sys.output_row(t, &self.x, w, row)
    }

    /// One step of length `h` at temperature `t` with inputs `w` (the system must be
    /// built); nothing is applied on failure.
    pub fn step(&mut self, t: f64, w: &[f64], h: f64) -> Result<(), ModelError> {
        self.load(w);
        let b = self.built.as_mut().expect("system built");
        if let Err(e) = b.prop.step(&mut self.scratch, t, &self.w, h) {
            return Err(ModelError::Failed(format!(
                "step failed (not applied): {e}"
            )));
        }
        if !self.scratch.as_slice().iter().all(|v| v.is_finite()) {
            return Err(ModelError::Failed(
                "the state became non-finite; step not applied".into(),
            ));
        }
        self.x.copy_from_slice(self.scratch.as_slice());
        Ok(())
    }

    /// The continuous state.
    pub fn state(&self) -> &[f64] {
        &self.x
    }

    /// Its dimension.
    pub fn nx(&self) -> usize {
        self.x.len()
    }

    /// Replace the continuous state (dimension checked by the caller).
    pub fn set_state(&mut self, x: &[f64]) {
        self.x.copy_from_slice(x);
    }

    /// Zero state, rebuild before the next use.
    pub fn reset(&mut self) {
        self.x.iter_mut().for_each(|v| *v = 0.0);
        self.dirty = true;
    }

    /// Set values of the model's `store` (docs/fmu.md §4); a changed parameter marks the
    /// system for a rebuild.
    pub fn write(
        &mut self,
        store: &mut VariableStore,
        ty: VarType,
        vrs: &[u32],
        values: &[f64],
        phase: Phase,
    ) -> Result<SetReport, ModelError> {
        let report = store.set(ty, vrs, values, phase)?;
        if report.parameters_changed {
            self.mark_dirty();
        }
        Ok(report)
    }

    /// Reset the model: `store` to its start values, the state to zero.
    pub fn reset_with(&mut self, store: &mut VariableStore) {
        store.reset();
        self.reset();
    }

    /// The model state: the values of `store` and the continuous state
    /// ([`crate::fmu::model::state_bytes`]).
    pub fn state_to_bytes(&self, store: &VariableStore) -> Vec<u8> {
        state_bytes::encode(store.values(), self.state())
    }

    /// Check a model state against `store` and this system without applying it.
    pub fn validate_state(&self, store: &VariableStore, bytes: &[u8]) -> Result<(), ModelError> {
        decode_state(bytes, store, self.nx()).map(|_| ())
    }

    /// Restore a model state into `store` and this system; a changed parameter marks the
    /// system for a rebuild. Nothing is applied when the state is refused.
    pub fn restore_state(
        &mut self,
        store: &mut VariableStore,
        bytes: &[u8],
    ) -> Result<(), ModelError> {
        let (values, x) = decode_state(bytes, store, self.nx())?;
        let changed = store.replace(values).map_err(ModelError::Refused)?;
        self.set_state(&x);
        if changed {
            self.mark_dirty();
        }
        Ok(())
    }
}

/// The typed get/set methods of [`crate::fmu::model::FmuModel`] for a model that has
/// `fn read(&mut self, ty, vrs, out: &mut [f64])` and
/// `fn write(&mut self, ty, vrs, values: &[f64], phase)` over its table of f64 values.
macro_rules! typed_access_via_f64 {
    () => {
        fn set_real(
            &mut self,
            vrs: &[u32],
            values: &[f64],
            phase: $crate::fmu::model::Phase,
        ) -> Result<$crate::fmu::model::SetReport, $crate::fmu::model::ModelError> {
            self.write($crate::fmu::variables::VarType::Real, vrs, values, phase)
        }
        fn set_integer(
            &mut self,
            vrs: &[u32],
            values: &[i32],
            phase: $crate::fmu::model::Phase,
        ) -> Result<$crate::fmu::model::SetReport, $crate::fmu::model::ModelError> {
            let v = $crate::fmu::model::convert::integers(values);
            self.write($crate::fmu::variables::VarType::Integer, vrs, &v, phase)
        }
        fn set_boolean(
            &mut self,
            vrs: &[u32],
            values: &[bool],
            phase: $crate::fmu::model::Phase,
        ) -> Result<$crate::fmu::model::SetReport, $crate::fmu::model::ModelError> {
            let v = $crate::fmu::model::convert::booleans(values);
            self.write($crate::fmu::variables::VarType::Boolean, vrs, &v, phase)
        }
        fn get_real(
            &mut self,
            vrs: &[u32],
            out: &mut [f64],
        ) -> Result<(), $crate::fmu::model::ModelError> {
            self.read($crate::fmu::variables::VarType::Real, vrs, out)
        }
        fn get_integer(
            &mut self,
            vrs: &[u32],
            out: &mut [i32],
        ) -> Result<(), $crate::fmu::model::ModelError> {
            let mut tmp = vec![0.0; vrs.len()];
            self.read($crate::fmu::variables::VarType::Integer, vrs, &mut tmp)?;
            for (o, v) in out.iter_mut().zip(&tmp) {
                *o = *v as i32;
            }
            Ok(())
        }
        fn get_boolean(
            &mut self,
            vrs: &[u32],
            out: &mut [bool],
        ) -> Result<(), $crate::fmu::model::ModelError> {
            let mut tmp = vec![0.0; vrs.len()];
            self.read($crate::fmu::variables::VarType::Boolean, vrs, &mut tmp)?;
            for (o, v) in out.iter_mut().zip(&tmp) {
                *o = *v != 0.0;
            }
            Ok(())
        }
    };
}
pub(crate) use typed_access_via_f64;

/// Decode a model state of `values` + `x` (see [`crate::fmu::model::state_bytes`]) and check
/// it against `store` and `nx`.
fn decode_state(
    bytes: &[u8],
    store: &VariableStore,
    nx: usize,
) -> Result<(Vec<f64>, Vec<f64>), ModelError> {
    let (values, x) = state_bytes::decode(bytes).map_err(ModelError::Refused)?;
    if x.len() != nx || values.len() != store.vars().len() {
        return Err(ModelError::Refused(format!(
            "state dimensions {} / {} do not match {} / {}",
            x.len(),
            values.len(),
            nx,
            store.vars().len()
        )));
    }
    store.validate(&values).map_err(ModelError::Refused)?;
    Ok((values, x))
}

/// The watch on the temperature input's rate (docs/fmu.md §7.1): a controller designed for
/// `|dT/dt| <= bound` (`design.temperature_rate_bound_degF_s`) keeps its guarantees only
/// along such trajectories, so the first time the temperature moves faster between two
/// steps (`|T_k+1 - T_k| / (t_k+1 - t_k) > bound`) the model raises ONE warning per instance
/// (again only after a reset). No bound: never.
#[derive(Debug, Clone, PartialEq)]
pub struct RateWatch {
    bound: Option<f64>,
    /// (communication time, temperature) of the last successful step.
    last: Option<(f64, f64)>,
    warned: bool,
    pending: Option<String>,
}

impl RateWatch {
    /// A watch for `bound` degF/s (`None`: unbounded).
    pub fn new(bound: Option<f64>) -> Self {
        RateWatch {
            bound,
            last: None,
            warned: false,
            pending: None,
        }
    }

    /// Record a successful step from time `time` with the temperature `temp` held over it.
    pub fn observe(&mut self, time: f64, temp: f64) {
        if let (Some(bound), Some((t0, temp0))) = (self.bound, self.last) {
            let dt = time - t0;
            let rate = (temp - temp0).abs() / dt;
            if !self.warned && dt > 0.0 && rate > bound {
                self.warned = true;
                self.pending = Some(format!(
                    "the temperature changed by {:.6e} degF in {dt:.6e} s (t = {t0} -> {time}), \
                     a rate of {rate:.6e} degF/s, faster than the bound of {bound} degF/s the \
                     controller was designed for (design.temperature_rate_bound_degF_s): its \
                     guarantees (gamma_certified and the stored certificates) no longer hold \
                     for this trajectory (warned once per instance)",
                    temp - temp0
                ));
            }
        }
        self.last = Some((time, temp));
    }

    /// The pending warning, once.
    pub fn take(&mut self) -> Option<String> {
        self.pending.take()
    }

    /// Forget the last step (a restored state: the next step starts a new history).
    pub fn forget_last(&mut self) {
        self.last = None;
        self.pending = None;
    }

    /// Back to a fresh instance (the warning may be raised again).
    pub fn reset(&mut self) {
        *self = RateWatch::new(self.bound);
    }
}

#[cfg(test)]
mod rate_tests {
    use super::RateWatch;

    #[test]
    fn warns_once_when_the_rate_exceeds_the_bound() {
        let mut w = RateWatch::new(Some(500.0));
        w.observe(0.0, 0.0);
        w.observe(0.01, 5.0); // 500 degF/s: at the bound, no warning
        assert_eq!(w.take(), None);
        w.observe(0.02, 10.1); // 510 degF/s
        let m = w.take().expect("a warning");
        assert!(
            m.contains("500 degF/s") && m.contains("no longer hold"),
            "{m}"
        );
        w.observe(0.03, 100.0);
        assert_eq!(w.take(), None, "one warning per instance");
        w.reset();
        w.observe(0.0, 0.0);
        w.observe(0.01, -100.0);
        assert!(w.take().is_some(), "again after a reset");
        let mut free = RateWatch::new(None);
        free.observe(0.0, 0.0);
        free.observe(1e-3, 5000.0);
        assert_eq!(free.take(), None);
    }
}
