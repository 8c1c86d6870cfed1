//! What the FMU computes for each item of `coupler.draftGearModel` as its model description
//! declares them: the items and codes are read from the FMI 3.0 description's
//! EnumerationType, the instance is driven through the FMI 2.0 C API with that code, and
//! `coupler.force` is recorded bit for bit over a buff-and-release cycle. Used by
//! tests/choice_drift.rs in-process and, as `main`, in a copy of the crate built from a
//! reordered variables.toml.

use super::common::{Fmu, Skin};
use coupler_draft_gear::fmi2::types::Fmi2Status;
use coupler_draft_gear::fmi3::MODEL_DESCRIPTION_XML;
use coupler_draft_gear::variables::{Integer, Real};

/// (item name, code) of an EnumerationType of the FMI 3.0 model description, in file order.
pub fn declared_items(xml: &str, enumeration: &str) -> Vec<(String, i32)> {
    let start = xml.find(&format!("<EnumerationType name=\"{enumeration}\"")).expect("the enumeration");
    let body = &xml[start..start + xml[start..].find("</EnumerationType>").expect("its end")];
    let attr = |item: &str, name: &str| -> String {
        let from = item.find(&format!("{name}=\"")).expect("the attribute") + name.len() + 2;
        item[from..from + item[from..].find('"').unwrap()].to_string()
    };
    body.split("<Item ").skip(1).map(|item| (attr(item, "name"), attr(item, "value").parse().unwrap())).collect()
}

/// `coupler.force` (bits) over 300 steps of 1 ms, b pushed 30 mm into buff and back, on a
/// 13A/QKX-100 side b (the draft-gear laws differ in the hysteresis of that cycle).
pub fn force_history(draft_gear_code: i32) -> Vec<u64> {
    let fmu = Fmu::initialized("drift", |f| {
        assert_eq!(f.set_integer(Integer::CouplerDraftGearModel, draft_gear_code), Fmi2Status::Ok);
    });
    let x0 = Real::BX.info().start;
    (0..300)
        .map(|k| {
            let t = k as f64 * 1e-3;
            let (x, v) = if t < 0.15 { (0.2 * t, 0.2) } else { (0.2 * (0.3 - t), -0.2) };
            assert_eq!(fmu.set_reals(&[Real::BX, Real::BVx], &[x0 + x, v]), Fmi2Status::Ok);
            let (status, force) = fmu.get_reals(&[Real::CouplerForce]);
            assert_eq!(status, Fmi2Status::Ok);
            assert_eq!(fmu.do_step(t, 1e-3), Fmi2Status::Ok);
            force[0].to_bits()
        })
        .collect()
}

/// One line per declared item: `name code bits...`.
pub fn report() -> String {
    declared_items(MODEL_DESCRIPTION_XML, "DraftGearModel")
        .into_iter()
        .map(|(name, code)| {
            let bits: Vec<String> = force_history(code).iter().map(|b| format!("{b:016x}")).collect();
            format!("{name} {code} {}\n", bits.join(" "))
        })
        .collect()
}
