//! Issue 14, item 5 (logging): with logCalls on, a refused call logs only its `[ERROR]`, no
//! `[OK]` trace before it; a call that succeeded is traced once, after it ran, with the state
//! it was called in (and the state it left). FMI 2 here; FMI 3 in `fmi3.rs`.

mod common;

use std::ptr::null_mut;

use common::*;
use hyperlpv_fmi::fmi2Status::*;
use hyperlpv_fmi::*;

#[test]
fn a_refused_call_logs_only_its_error() {
    let f = setup("log-calls", "");
    let i = Inst::new(&f, Variant::ClosedLoop);
    unsafe {
        assert_eq!(
            fmi2SetDebugLogging(i.c, fmi2True, 0, std::ptr::null()),
            fmi2OK
        );
        let log = i.take_log();
        assert_eq!(log.len(), 1, "{log:?}");
        assert_eq!(log[0].category, "logCalls");
        assert_eq!(log[0].text, "fmi2SetDebugLogging (state Instantiated)");
        setup_enter(i.c);
        assert_eq!(fmi2ExitInitializationMode(i.c), fmi2OK);
        let log = i.take_log();
        assert_eq!(
            log.iter().map(|m| m.text.as_str()).collect::<Vec<_>>(),
            [
                "fmi2SetupExperiment (state Instantiated)",
                "fmi2EnterInitializationMode (state Instantiated -> InitializationMode)",
                "fmi2ExitInitializationMode (state InitializationMode -> StepComplete)",
            ]
        );
        assert_eq!(fmi2Terminate(i.c), fmi2OK);
        i.take_log();
        // the case of the issue: fmi2DoStep in Terminated
        assert_eq!(fmi2DoStep(i.c, 0.0, 1e-3, fmi2False), fmi2Error);
        let log = i.take_log();
        assert_eq!(log.len(), 1, "{log:?}");
        assert_eq!(log[0].status, fmi2Error);
        assert_eq!(log[0].category, "logStatusError");
        assert_eq!(
            log[0].text,
            "fmi2DoStep: not allowed in this state (state Terminated)"
        );
        // allowed by the state, refused for its arguments: no trace either
        assert_eq!(fmi2GetFMUstate(i.c, null_mut()), fmi2Error);
        let vr = 999u32;
        let mut x = 0.0;
        assert_eq!(fmi2GetReal(i.c, &vr, 1, &mut x), fmi2Error);
        let log = i.take_log();
        assert_eq!(log.len(), 2, "{log:?}");
        assert!(log.iter().all(|m| m.status == fmi2Error), "{log:?}");
        // a Discard is logged as such, without an OK trace
        assert_eq!(fmi2Reset(i.c), fmi2OK);
        i.take_log();
        let t = 0u32;
        assert_eq!(fmi2SetReal(i.c, &t, 1, &f64::NAN), fmi2Discard);
        let log = i.take_log();
        assert_eq!(log.len(), 1, "{log:?}");
        assert_eq!(log[0].status, fmi2Discard);
    }
}
