//! Step 1: gamma minimization, in the change of variables (all vertices jointly, with the
//! disk when configured) or in the projection form (`X, Y` only, without the disk).

use super::lmis::{coupling, form_lmis, form_vars, LmiForm};
use super::report::{solve_reported, SolveReport};
use super::SynthesisOptions;
use crate::error::{Error, Result};
use crate::interconnect::GeneralizedPlant;
use crate::sdp::{Sdp, Sense};

/// Step 1's result.
#[derive(Debug, Clone)]
pub struct GammaMin {
    /// The synthesis LMI bound (minimum gamma); NOT a certified number.
    pub gamma_opt: f64,
    /// The LMI form the minimization was solved in.
    pub form: LmiForm,
    /// Solver report of the minimization.
    pub solve: SolveReport,
}

/// Minimize gamma subject to the synthesis LMIs of `form` and `[X I; I Y] > 0`.
pub fn minimize_gamma(
    p: &GeneralizedPlant,
    form: LmiForm,
    opts: &SynthesisOptions,
    log: &mut dyn FnMut(&str),
) -> Result<GammaMin> {
    let mut sdp = Sdp::new();
    let v = form_vars(p, form, &mut sdp);
    let g = sdp.scalar();
    sdp.minimize_scalar(&g, 1.0);
    form_lmis(p, form, &v, Err(&g), opts, &mut sdp)?;
    sdp.constrain(
        "coupling [X I; I Y]",
        coupling(p.nx(), &v.x, &v.y, None)?,
        Sense::Psd,
        opts.margin,
    );
    let name = format!("gamma minimization ({})", form.name());
    let s = solve_reported(&sdp, &name, opts, log)?;
    let gamma_opt = s.scalar(&g);
    if !(gamma_opt.is_finite() && gamma_opt > 0.0) {
        return Err(Error::numerical(
            "synthesize",
            format!("gamma minimization returned gamma = {gamma_opt}"),
        ));
    }
    Ok(GammaMin {
        gamma_opt,
        form,
        solve: SolveReport::from(&name, &s),
    })
}
