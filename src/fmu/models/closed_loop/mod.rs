//! `HypersonicLPV`: the flexible vehicle's inner loop (plant, desired model, scheduled
//! controller K(T)) as one system affine in the temperature, stepped by exact zero-order
//! hold. Inputs temperature, elevon command and the engine port `thrust` (docs/system.md §2); parameters for the controller switch, the
//! scheduling mode and the three real uncertainties.

pub mod variables;

use crate::fmu::model::{FmuModel, ModelError, ModelInfo, Phase, Resources, SetReport};
use crate::fmu::models::{load_controller, typed_access_via_f64, AffineCore, RateWatch};
use crate::fmu::variables::{Causality, VarType, VariableStore};
use crate::sim::closed_loop::{closed_loop_piecewise, out, states};
use crate::sim::thrust::with_thrust_input_piecewise;
use crate::sim::{LoopSettings, PhysicalPlant, ScheduledController, Scheduling};

use variables::{vr, VARIABLES};

/// The model's static side.
pub static INFO: ModelInfo = ModelInfo {
    model_identifier: "HypersonicLPV",
    description: "Flexible hypersonic vehicle inner loop (Mach 8 linearization) with the gain-scheduled LPV H-infinity controller K(T); linear, unsaturated, perturbations about trim",
    variables: VARIABLES,
    uses_controller: true,
    documentation_html: DOCUMENTATION,
    instantiate,
};

const DOCUMENTATION: &str = "<h2>Reference scenario (seed Fig. 9)</h2>\n<p>A 0.1 rad elevon step at t = 0 with the temperature ramping \
     linearly from 0 to 5000 degF in 10 s; compare open loop (<code>controller_enabled = false</code>), the \
     desired model (<code>alpha_desired</code>) and the scheduled closed loop.</p>\n\
     <h2>Simulating with FMPy</h2>\n<pre>\nimport numpy as np\nfrom fmpy import simulate_fmu\n\n\
     t = np.array([0.0, 10.0])\ninputs = np.array(list(zip(t, [0.0, 5000.0], [0.1, 0.1])),\n\
     \x20                 dtype=[('time', float), ('temperature', float), ('elevon_cmd', float)])\n\
     closed = simulate_fmu('HypersonicLPV.fmu', stop_time=10.0, output_interval=1e-3, input=inputs,\n\
     \x20                     output=['alpha', 'alpha_desired', 'controller_cmd'])\n\
     open_ = simulate_fmu('HypersonicLPV.fmu', stop_time=10.0, output_interval=1e-3, input=inputs,\n\
     \x20                    start_values={'controller_enabled': False}, output=['alpha'])\n</pre>\n\
     <p>(FMPy interpolates a table input linearly and samples it at the communication points.)</p>\n";

fn instantiate(res: &Resources<'_>) -> Result<Box<dyn FmuModel>, ModelError> {
    Ok(Box::new(ClosedLoopModel::new(res)?))
}

/// Table positions of the variables the model reads.
struct Slots {
    temperature: usize,
    elevon_cmd: usize,
    thrust: usize,
    controller_enabled: usize,
    scheduling: usize,
    delta_damping: usize,
    delta_frequency: usize,
    delta_mode_shape: usize,
}

/// One instance of the closed loop.
pub struct ClosedLoopModel {
    store: VariableStore,
    slots: Slots,
    plant: PhysicalPlant,
    controller: ScheduledController,
    core: AffineCore,
    rate: RateWatch,
}

impl ClosedLoopModel {
    /// Build from the FMU's resources.
    pub fn new(res: &Resources<'_>) -> Result<Self, ModelError> {
        let (file, controller) = load_controller(res)?;
        let plant = crate::sim::plant::from_model_and_design(&file.design)
            .map_err(|e| ModelError::Failed(format!("plant from the controller's design: {e}")))?;
        let store = VariableStore::new(VARIABLES);
        let slots = Slots {
            temperature: store.index_of(VarType::Real, vr::TEMPERATURE),
            elevon_cmd: store.index_of(VarType::Real, vr::ELEVON_CMD),
            thrust: store.index_of(VarType::Real, vr::THRUST),
            controller_enabled: store.index_of(VarType::Boolean, vr::CONTROLLER_ENABLED),
            scheduling: store.index_of(VarType::Integer, vr::SCHEDULING),
            delta_damping: store.index_of(VarType::Real, vr::DELTA_DAMPING),
            delta_frequency: store.index_of(VarType::Real, vr::DELTA_FREQUENCY),
            delta_mode_shape: store.index_of(VarType::Real, vr::DELTA_MODE_SHAPE),
        };
        let nx = states::CONTROLLER + controller.order();
        Ok(ClosedLoopModel {
            store,
            slots,
            plant,
            controller,
            core: AffineCore::new(nx, 2),
            rate: RateWatch::new(file.design.temperature_rate_bound_degF_s),
        })
    }

    /// w = [elevon_cmd, thrust], the closed loop's inputs besides T.
    fn inputs(&self) -> [f64; 2] {
        [
            self.store.at(self.slots.elevon_cmd),
            self.store.at(self.slots.thrust),
        ]
    }

    fn settings(&self) -> LoopSettings {
        let s = &self.store;
        LoopSettings {
            controller_enabled: s.at(self.slots.controller_enabled) != 0.0,
            scheduling: Scheduling::from_code(s.at(self.slots.scheduling) as i32)
                .unwrap_or(Scheduling::Lpv),
            delta_damping: s.at(self.slots.delta_damping),
            delta_frequency: s.at(self.slots.delta_frequency),
            delta_mode_shape: s.at(self.slots.delta_mode_shape),
        }
    }

    fn ensure(&mut self) -> Result<(), ModelError> {
        if self.core.is_current() {
            return Ok(());
        }
        let settings = self.settings();
        let (plant, controller) = (&self.plant, &self.controller);
        self.core.ensure(|| {
            closed_loop_piecewise(plant, controller, &settings)
                .and_then(with_thrust_input_piecewise)
        })
    }

    /// Values of `vrs`; each output is computed alone at the current state, temperature and
    /// inputs (one row of the output map, docs/simulation.md §5.1), nothing allocated.
    fn read(&mut self, ty: VarType, vrs: &[u32], out: &mut [f64]) -> Result<(), ModelError> {
        if self.store.reads_output(ty, vrs)? {
            self.ensure()?;
        }
        let t = self.store.at(self.slots.temperature);
        let w = self.inputs();
        for (o, r) in out.iter_mut().zip(vrs) {
            let k = self.store.index_checked(ty, *r)?;
            if self.store.vars()[k].causality != Causality::Output {
                *o = self.store.at(k);
                continue;
            }
            let row = match *r {
                vr::ALPHA => out::ALPHA,
                vr::ALPHA_DESIRED => out::ALPHA_DESIRED,
                vr::ALPHA_MEASURED => out::ALPHA_MEASURED,
                vr::ELEVON => out::ELEVON,
                vr::CONTROLLER_CMD => out::CONTROLLER_CMD,
                vr::PITCH_RATE => out::PITCH_RATE,
                vr::PITCH_ANGLE => out::PITCH_ANGLE,
                vr::VELOCITY => out::VELOCITY,
                vr::ALTITUDE => out::ALTITUDE,
                vr::MODE_FREQUENCY | vr::MODE_DAMPING => {
                    let (f, z) = self.plant.mode_frequency_damping(
                        t,
                        self.store.at(self.slots.delta_damping),
                        self.store.at(self.slots.delta_frequency),
                    );
                    *o = if *r == vr::MODE_FREQUENCY { f } else { z };
                    continue;
                }
                other => unreachable!("output value reference {other} has no row"),
            };
            *o = self.core.output(t, &w, row);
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

impl FmuModel for ClosedLoopModel {
    fn info(&self) -> &'static ModelInfo {
        &INFO
    }

    typed_access_via_f64!();

    fn exit_initialization(&mut self) -> Result<(), ModelError> {
        self.ensure()
    }

    fn do_step(&mut self, t: f64, h: f64) -> Result<(), ModelError> {
        self.ensure()?;
        let temp = self.store.at(self.slots.temperature);
        let w = self.inputs();
        self.core.step(temp, &w, h)?;
        self.rate.observe(t, temp);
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
