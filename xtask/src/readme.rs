//! The blocks of README.md (and docs/model.md) that restate the interface, generated from the variable table and
//! the choices (both generated from modelDescription/variables.toml), so that they cannot
//! drift: `cargo run -p xtask -- readme` rewrites each block between
//! `<!-- generated: NAME ... -->` and `<!-- end of generated block -->`, and a test fails when
//! README.md differs from what it would write.
//!
//! The coupler's blocks come from its variable table (linked); the locomotive section's
//! (`section-interface`, `section-example`) from its locomotive-section/modelDescription/variables.toml,
//! read with the generator's own parser (build/source.rs), since xtask links no second model.

use coupler_draft_gear::choices::SystemKind;
use coupler_draft_gear::variables::{Causality, VarInfo, INTEGER_INFO, INTEGER_ITEMS, REAL_INFO, STR_INFO};

#[path = "../../build/source.rs"]
#[allow(dead_code)] // the parser's other products (GUID, checks) are the build scripts'
mod source;

const END: &str = "<!-- end of generated block -->";

/// The locomotive section's interface as authored.
const SECTION_VARIABLES: &str = include_str!("../../locomotive-section/modelDescription/variables.toml");

/// The files with generated blocks (from the workspace root), and their blocks.
pub const FILES: [(&str, &[&str]); 2] = [
    ("README.md", &["example", "interface", "choices", "section-example", "section-interface"]),
    ("docs/model.md", &["codes"]),
];

/// The fmpy example of the README and of the variable page: 13A/QKX-100 on both sides of
/// the FMU at `fmu`.
pub fn fmpy_example(fmu: &str) -> String {
    let qkx = SystemKind::QKX100_13A.code();
    format!(
        "from fmpy import simulate_fmu
import numpy as np
t = np.linspace(0, 20, 2001)                        # b closes in by 80 mm, then releases
ramp = np.where(t <= 10, t / 10, (20 - t) / 10)
sig = np.zeros(len(t), dtype=[('time', float), ('b.x', float), ('b.vx', float)])
sig['time'], sig['b.x'], sig['b.vx'] = t, -17.312 + 0.08 * ramp, np.where(t < 10, 0.008, -0.008)
res = simulate_fmu('{fmu}', stop_time=20, output_interval=0.01, input=sig,
                   start_values={{'a.system': {qkx}, 'b.system': {qkx}}},   # 13A/QKX-100 on both sides
                   output=['coupler.force', 'coupler.compression', 'coupler.dissipatedEnergy'])
print(res['coupler.force'].max() / 1e3, 'kN peak buff')
"
    )
}

/// The fmpy example of the locomotive section's variable page (and README): braking from
/// 72 km/h with 150 kN of electric brake, the first wheelset offset by 3 mm.
pub fn section_fmpy_example(fmu: &str) -> String {
    format!(
        "from fmpy import simulate_fmu
import numpy as np
t = np.linspace(0, 10, 11)
sig = np.zeros(len(t), dtype=[('time', float), ('brakeForce', float)])
sig['time'], sig['brakeForce'] = t, 150e3                 # 150 kN of electric brake
res = simulate_fmu('{fmu}', stop_time=10, step_size=1e-3, output_interval=0.01, input=sig,
                   start_values={{'initial.speed': 20.0, 'initial.wheelsetLateralOffset': 0.003}},
                   output=['speed', 'wheelset1.y', 'wheel1L.YQ', 'energy.residual'])
print(res['speed'][-1] * 3.6, 'km/h after 10 s;', abs(res['wheelset1.y']).max() * 1e3, 'mm peak offset')
"
    )
}

/// A variable's name with its side written `B.` (a. and b. are one row).
fn sided(name: &str) -> Option<String> {
    name.strip_prefix("a.").map(|rest| format!("B.{rest}"))
}

/// The names of `vars` once each, a.x and b.x as B.x, in table order.
fn names<T>(vars: &[&VarInfo<T>]) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for v in vars {
        if v.name.starts_with("b.") {
            continue;
        }
        let name = sided(v.name).unwrap_or_else(|| v.name.to_string());
        if !out.contains(&name) {
            out.push(name);
        }
    }
    out
}

fn units<T>(vars: &[&VarInfo<T>]) -> String {
    let mut out: Vec<&str> = Vec::new();
    for v in vars {
        let unit = if v.unit.is_empty() { "-" } else { v.unit };
        if !out.contains(&unit) {
            out.push(unit);
        }
    }
    out.join(", ")
}

fn code_list(names: &[String]) -> String {
    names.iter().map(|n| format!("`{n}`")).collect::<Vec<_>>().join(" ")
}

/// The interface table: every variable, by group.
fn interface() -> String {
    let reals = |c: Causality| REAL_INFO.iter().filter(|v| v.causality == c).collect::<Vec<_>>();
    let (inputs, outputs) = (reals(Causality::Input), reals(Causality::Output));
    let (side_outputs, connection_outputs): (Vec<_>, Vec<_>) =
        outputs.into_iter().partition(|v| v.name.starts_with("a.") || v.name.starts_with("b."));
    let parameters: Vec<_> = reals(Causality::Parameter);
    let (overrides, own): (Vec<_>, Vec<_>) = parameters.into_iter().partition(|v| v.name.contains(".override."));
    let calculated = reals(Causality::CalculatedParameter);
    let choices: Vec<_> = INTEGER_INFO.iter().collect();
    let strings: Vec<_> = STR_INFO.iter().collect();
    let mut rows = vec![
        ("inputs (world frame)".to_string(), code_list(&names(&inputs)), units(&inputs)),
        ("outputs of each side".to_string(), code_list(&names(&side_outputs)), units(&side_outputs)),
        ("outputs of the connection".to_string(), code_list(&names(&connection_outputs)), units(&connection_outputs)),
        ("choices (below)".to_string(), code_list(&names(&choices)), "-".to_string()),
    ];
    let mut own_names = names(&strings);
    own_names.extend(names(&own));
    let mut own_units = units(&own);
    if !strings.is_empty() {
        own_units = format!("-, {own_units}");
    }
    rows.push(("parameters".to_string(), code_list(&own_names), own_units));
    rows.push((
        "calculated parameters (read-only: the values in effect)".to_string(),
        code_list(&names(&calculated)),
        units(&calculated),
    ));
    let override_names: Vec<String> = names(&overrides);
    rows.push(("overrides (start -1: the preset's value)".to_string(), code_list(&override_names), units(&overrides)));
    let mut t = String::from("| group | variables (B. = a. or b.) | units |\n|---|---|---|\n");
    for (group, vars, units) in rows {
        t.push_str(&format!("| {group} | {vars} | {units} |\n"));
    }
    t
}

/// The choices table (codes as the model description declares them) and how masters set one.
fn choices() -> String {
    let mut t = codes();
    let qkx = SystemKind::QKX100_13A.code();
    t.push_str(&format!(
        "
How each master sets them (13A/QKX-100 on side a, code {qkx}):
- fmpy: `start_values={{'a.system': {qkx}}}`; `FMU2Slave.setInteger([vr], [{qkx}])` before
  `enterInitializationMode`;
- libcosim (libcosimpy): `execution.integer_initial_value(slave_index, vr, {qkx})`, or in an SSP
  parameter file `<ssv:Parameter name=\"a.system\"><ssv:Integer value=\"{qkx}\"/></ssv:Parameter>`
  (fmpy.ssp reads the same file);
- FMU Manipulation Toolbox containers: a start value `[\"coupler1.fmu\", \"a.system\", \"{qkx}\"]`.
"
    ));
    t
}

/// The table of the choices: each with its start item and its items by code.
fn codes() -> String {
    let width = INTEGER_ITEMS.iter().map(|items| items.len()).max().unwrap_or(0);
    let mut t = String::from("| parameter | start |");
    for code in 1..=width {
        t.push_str(&format!(" {code} |"));
    }
    t.push_str("\n|---|---|");
    t.push_str(&"---|".repeat(width));
    t.push('\n');
    let mut done: Vec<String> = Vec::new();
    for (k, v) in INTEGER_INFO.iter().enumerate() {
        let row = match (v.name.strip_prefix("a."), v.name.starts_with("b.")) {
            (Some(rest), _) => format!("`{}`, `b.{rest}`", v.name),
            (None, true) => continue,
            (None, false) => format!("`{}`", v.name),
        };
        if done.contains(&row) {
            continue;
        }
        let items = INTEGER_ITEMS[k];
        let start = usize::try_from(v.start - 1).ok().and_then(|i| items.get(i)).expect("a start item");
        t.push_str(&format!("| {row} | `{start}` |"));
        for code in 0..width {
            match items.get(code) {
                Some(item) => t.push_str(&format!(" `{item}` |")),
                None => t.push_str(" |"),
            }
        }
        t.push('\n');
        done.push(row);
    }
    t
}

/// Names that differ only in their numbers once each, the numbers as a range:
/// `wheelset1.y wheelset2.y ...` as `wheelset1..4.y`.
fn numbered(names: &[String]) -> Vec<String> {
    let key = |n: &str| n.chars().map(|c| if c.is_ascii_digit() { '#' } else { c }).collect::<String>();
    let mut groups: Vec<(String, Vec<&str>)> = Vec::new();
    for n in names {
        match groups.iter_mut().find(|(k, _)| *k == key(n)) {
            Some((_, members)) => members.push(n),
            None => groups.push((key(n), vec![n])),
        }
    }
    groups
        .into_iter()
        .map(|(k, members)| match (members.first(), members.last(), k.matches('#').count()) {
            (Some(first), Some(last), 1) if members.len() > 1 => {
                let digit = |s: &str| s.chars().find(char::is_ascii_digit).expect("a number");
                k.replace('#', &format!("{}..{}", digit(first), digit(last)))
            }
            _ => members.join(" "),
        })
        .flat_map(|s| s.split(' ').map(str::to_string).collect::<Vec<_>>())
        .collect()
}

/// The locomotive section's interface table, by group, and its choices.
fn section_interface() -> String {
    let mut src: source::Source = toml::from_str(SECTION_VARIABLES).expect("locomotive-section's variables.toml");
    source::unroll(&mut src);
    let vars = source::expand(&src);
    let of = |c: source::Causality, pick: &dyn Fn(&str) -> bool| -> (Vec<String>, String) {
        let chosen: Vec<&source::Var> =
            vars.iter().filter(|v| v.causality == c && v.kind == source::Type::Real && pick(&v.name)).collect();
        let mut units: Vec<&str> = Vec::new();
        for v in &chosen {
            let u = v.unit.as_deref().unwrap_or("-");
            if !units.contains(&u) {
                units.push(u);
            }
        }
        (chosen.iter().map(|v| v.name.clone()).collect(), units.join(", "))
    };
    // The carbody's outputs: those named as one side's motion inputs of the coupler.
    let coupler_inputs: Vec<&str> = REAL_INFO
        .iter()
        .filter(|v| v.causality == Causality::Input)
        .filter_map(|v| v.name.strip_prefix("a."))
        .collect();
    let carbody = |n: &str| coupler_inputs.contains(&n);
    let mut rows = vec![
        ("inputs (world frame)", of(source::Causality::Input, &|_| true)),
        ("outputs: the carbody (as the coupler's `a.*`, `b.*` inputs)", of(source::Causality::Output, &carbody)),
        (
            "outputs: wheelsets, wheels, stops, carbody",
            of(source::Causality::Output, &|n| {
                !carbody(n) && !n.starts_with("energy.") && !n.starts_with("trackProbe")
            }),
        ),
        (
            "outputs: the track at the probes (world frame)",
            of(source::Causality::Output, &|n| n.starts_with("trackProbe")),
        ),
        ("outputs: energy since the start", of(source::Causality::Output, &|n| n.starts_with("energy."))),
    ];
    // Parameters grouped by their first name segment, numbered items (`trackProbe1.offset`) as one.
    let group_of =
        |name: &str| name.split('.').next().unwrap_or("").trim_end_matches(|c: char| c.is_ascii_digit()).to_string();
    let mut prefixes: Vec<String> = Vec::new();
    for v in vars.iter().filter(|v| v.causality == source::Causality::Parameter && v.kind == source::Type::Real) {
        let prefix = group_of(&v.name);
        if !prefixes.contains(&prefix) {
            prefixes.push(prefix);
        }
    }
    let mut t = String::from("| group | variables | units |\n|---|---|---|\n");
    for (group, (names, units)) in rows.drain(..) {
        t.push_str(&format!("| {group} | {} | {units} |\n", code_list(&numbered(&names))));
    }
    for prefix in prefixes {
        let (names, units) = of(source::Causality::Parameter, &|n| group_of(n) == prefix);
        let numbered_item = names.first().map_or(false, |n| n.split('.').next() != Some(prefix.as_str()));
        let label = if numbered_item { format!("{prefix}{{n}}") } else { prefix };
        t.push_str(&format!("| parameters `{label}.*` | {} | {units} |\n", code_list(&numbered(&names))));
    }
    t.push_str("\n| choice | start | items (code: item) |\n|---|---|---|\n");
    for v in vars.iter().filter(|v| v.kind == source::Type::Enumeration) {
        let declared = v.declared_type.as_deref().expect("a choice's type");
        let e = src.enumeration.iter().find(|e| e.name == declared).expect("its enumeration");
        let items: Vec<String> =
            e.items.iter().enumerate().map(|(i, [name, _])| format!("{}: `{name}`", i + 1)).collect();
        let start = match &v.start {
            Some(toml::Value::String(s)) => s.clone(),
            Some(toml::Value::Integer(code)) => e.items[*code as usize - 1][0].clone(),
            other => panic!("{}: start {other:?}", v.name),
        };
        t.push_str(&format!("| `{}` | `{start}` | {} |\n", v.name, items.join(", ")));
    }
    t
}

/// The generated blocks by name.
fn block(name: &str) -> Option<String> {
    match name {
        "interface" => Some(interface()),
        "choices" => Some(choices()),
        "codes" => Some(codes()),
        "example" => Some(format!("```python\n{}```\n", fmpy_example("target/fmu/CouplerDraftGear.fmu"))),
        "section-example" => {
            Some(format!("```python\n{}```\n", section_fmpy_example("target/fmu/LocomotiveSection.fmu")))
        }
        "section-interface" => Some(section_interface()),
        _ => None,
    }
}

/// `readme` with every generated block rewritten.
pub fn rewrite(readme: &str) -> Result<String, String> {
    let mut out = String::new();
    let mut rest = readme;
    while let Some(start) = rest.find("<!-- generated: ") {
        let header_end = start + rest[start..].find("-->").ok_or("an unterminated block header")? + 3;
        let name = rest[start + "<!-- generated: ".len()..].split_whitespace().next().unwrap_or("");
        let text = block(name).ok_or_else(|| format!("README.md: no generated block `{name}`"))?;
        let end = header_end + rest[header_end..].find(END).ok_or_else(|| format!("block `{name}` has no end"))?;
        out.push_str(&rest[..header_end]);
        out.push('\n');
        out.push_str(&text);
        out.push_str(END);
        rest = &rest[end + END.len()..];
    }
    out.push_str(rest);
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_generated_blocks_are_what_the_generator_writes() {
        for (file, blocks) in FILES {
            let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join(file);
            let text = std::fs::read_to_string(path).unwrap();
            for name in blocks {
                assert!(text.contains(&format!("<!-- generated: {name} ")), "{file} lacks the block {name}");
            }
            assert!(
                rewrite(&text).unwrap() == text,
                "{file}'s generated blocks are stale: run `cargo run -p xtask -- readme`"
            );
        }
    }

    #[test]
    fn numbered_names_are_a_range_and_every_section_variable_is_in_its_table() {
        let names: Vec<String> =
            ["wheelset1.y", "wheelset2.y", "wheelset3.y", "x", "front.Fx"].map(String::from).to_vec();
        assert_eq!(numbered(&names), ["wheelset1..3.y", "x", "front.Fx"]);
        let table = section_interface();
        let mut src: source::Source = toml::from_str(SECTION_VARIABLES).unwrap();
        source::unroll(&mut src);
        for v in source::expand(&src) {
            let listed = numbered(std::slice::from_ref(&v.name));
            let n = v.name.chars().filter(|c| c.is_ascii_digit()).count();
            // A numbered name is in its range (wheel2L.Y in `wheel1..4L.Y`), another as itself.
            let found = if n == 0 {
                table.contains(&format!("`{}`", listed[0]))
            } else {
                let pattern: String = v.name.chars().map(|c| if c.is_ascii_digit() { '#' } else { c }).collect();
                table.split('`').any(|cell| {
                    cell.contains("..") && cell.replacen(&cell[cell.find("..").unwrap() - 1..][..4], "#", 1) == pattern
                })
            };
            assert!(found, "{} is not in the section's table", v.name);
        }
    }

    #[test]
    fn every_choice_variable_and_item_is_in_the_choices_block() {
        let text = choices();
        for (k, v) in INTEGER_INFO.iter().enumerate() {
            assert!(text.contains(&format!("`{}`", v.name)), "{}", v.name);
            for item in INTEGER_ITEMS[k] {
                assert!(text.contains(&format!("`{item}`")), "{item}");
            }
        }
    }
}
