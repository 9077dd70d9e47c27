#![no_main]
//! Control-point CSV (`id,x,y,z,E,N,H`) and the fit on whatever it parses: rigid and Helmert.
use libfuzzer_sys::fuzz_target;
use wellbim::georef::{fit_control_points, read_control_points, FitOptions};

fuzz_target!(|data: &[u8]| {
    let p = wellbim_fuzz::file(data, "control.csv");
    let Ok(cps) = read_control_points(&p) else { return };
    for with_scale in [false, true] {
        let opts = FitOptions {
            with_scale,
            max_rms: f64::INFINITY,
            ..Default::default()
        };
        if let Ok(fit) = fit_control_points(&cps, &opts) {
            assert_eq!(fit.residuals.len(), cps.len());
            let t = fit.transform;
            let inv = t.inverse();
            let _ = inv.apply_point(t.apply_point([1.0, 2.0, 3.0]));
        }
    }
});
