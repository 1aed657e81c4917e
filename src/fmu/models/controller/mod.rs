//! `HypersonicLPVController`: the gain-scheduled controller K(T) alone (inputs
//! alpha_measured, alpha_desired and temperature; output controller_cmd), for a host that
//! closes the loop around its own plant.

pub mod variables;

use crate::fmu::model::{FmuModel, ModelError, ModelInfo, Phase, Resources, SetReport};
use crate::fmu::models::{load_controller, typed_access_via_f64, AffineCore, RateWatch};
use crate::fmu::variables::{Causality, VarType, VariableStore};
use crate::sim::{ScheduledController, Scheduling};

use variables::{vr, VARIABLES};

/// The model's static side.
pub static INFO: ModelInfo = ModelInfo {
    model_identifier: "HypersonicLPVController",
    description: "Gain-scheduled LPV H-infinity controller K(T) alone (inputs alpha_measured, alpha_desired, temperature; output controller_cmd)",
    variables: VARIABLES,
    uses_controller: true,
    documentation_html: DOCUMENTATION,
    instantiate,
};

const DOCUMENTATION: &str = "<h2>Use</h2>\n<p>Close the loop around your own plant: feed <code>alpha_measured</code> (y1) and \
     <code>alpha_desired</code> (y2), read <code>controller_cmd</code> (u) and add it to the elevon command. \
     <code>controller_cmd</code> has direct feedthrough from all three inputs (D_K(T)).</p>\n";

fn instantiate(res: &Resources<'_>) -> Result<Box<dyn FmuModel>, ModelError> {
    Ok(Box::new(ControllerModel::new(res)?))
}

/// One instance of the controller.
pub struct ControllerModel {
    store: VariableStore,
    temperature: usize,
    inputs: [usize; 2],
    scheduling: usize,
    controller: ScheduledController,
    core: AffineCore,
    rate: RateWatch,
}

impl ControllerModel {
    /// Build from the FMU's resources.
    pub fn new(res: &Resources<'_>) -> Result<Self, ModelError> {
        let (file, controller) = load_controller(res)?;
        let store = VariableStore::new(VARIABLES);
        let nx = controller.order();
        Ok(ControllerModel {
            temperature: store.index_of(VarType::Real, vr::TEMPERATURE),
            inputs: [
                store.index_of(VarType::Real, vr::ALPHA_MEASURED),
                store.index_of(VarType::Real, vr::ALPHA_DESIRED),
            ],
            scheduling: store.index_of(VarType::Integer, vr::SCHEDULING),
            store,
            controller,
            core: AffineCore::new(nx, 2),
            rate: RateWatch::new(file.design.temperature_rate_bound_degF_s),
        })
    }

    fn ensure(&mut self) -> Result<(), ModelError> {
        if self.core.is_current() {
            return Ok(());
        }
        let scheduling =
            Scheduling::from_code(self.store.at(self.scheduling) as i32).unwrap_or(Scheduling::Lpv);
        let controller = &self.controller;
        self.core.ensure(|| controller.piecewise_system(scheduling))
    }

    fn w(&self) -> [f64; 2] {
        [self.store.at(self.inputs[0]), self.store.at(self.inputs[1])]
    }

    fn read(&mut self, ty: VarType, vrs: &[u32], out: &mut [f64]) -> Result<(), ModelError> {
        let mut y = None;
        if self.store.reads_output(ty, vrs)? {
            self.ensure()?;
            let (t, w) = (self.store.at(self.temperature), self.w());
            y = Some(self.core.output(t, &w, 0));
        }
        for (o, r) in out.iter_mut().zip(vrs) {
            let k = self.store.index_checked(ty, *r)?;
            *o = match (self.store.vars()[k].causality, y) {
                (Causality::Output, Some(u)) => u,
                _ => self.store.at(k),
            };
        }
        Ok(())
    }

    fn write(
        &mut self,
        ty: VarType,
        vrs: &[u32],
        values: &[f64],
        phase: Phase,
    ) -> Result<SetReport, ModelError> {
        self.core.write(&mut self.store, ty, vrs, values, phase)
    }
}

impl FmuModel for ControllerModel {
    fn info(&self) -> &'static ModelInfo {
        &INFO
    }

    typed_access_via_f64!();

    fn exit_initialization(&mut self) -> Result<(), ModelError> {
        self.ensure()
    }

    fn do_step(&mut self, time: f64, h: f64) -> Result<(), ModelError> {
        self.ensure()?;
        let (t, w) = (self.store.at(self.temperature), self.w());
        self.core.step(t, &w, h)?;
        self.rate.observe(time, t);
        Ok(())
    }

    fn reset(&mut self) {
        self.core.reset_with(&mut self.store);
        self.rate.reset();
    }

    fn take_warning(&mut self) -> Option<String> {
        self.rate.take()
    }

    fn state_to_bytes(&self) -> Vec<u8> {
        self.core.state_to_bytes(&self.store)
    }

    fn validate_state(&self, bytes: &[u8]) -> Result<(), ModelError> {
        self.core.validate_state(&self.store, bytes)
    }

    fn restore_state(&mut self, bytes: &[u8]) -> Result<(), ModelError> {
        self.core.restore_state(&mut self.store, bytes)?;
        self.rate.forget_last();
        Ok(())
    }
}
