//! The FMI 2.0 modelDescription.xml from the parsed source. Choices (Enumerations in the
//! source) become Integer parameters with min/max and their items in the description, because
//! libcosim ignores Enumeration variables.

use crate::source::{enumeration, xml_escape, Binding, Causality, Depends, Source, Type, Var};
use std::collections::BTreeMap;
use std::fmt::Write as _;

pub fn start_attr(v: &Var) -> String {
    match &v.start {
        None => String::new(),
        Some(toml::Value::Float(x)) => format!(" start=\"{x:?}\""),
        Some(toml::Value::Integer(i)) if v.kind == Type::Real => format!(" start=\"{:?}\"", *i as f64),
        Some(toml::Value::Integer(i)) => format!(" start=\"{i}\""),
        Some(toml::Value::String(s)) => format!(" start=\"{}\"", xml_escape(s)),
        Some(other) => panic!("{}: bad start {other}", v.name),
    }
}

/// The description of a choice: the variable's own, then its items with their codes.
fn choice_description(src: &Source, v: &Var) -> String {
    let e = enumeration(src, v);
    let items: Vec<String> =
        e.items.iter().enumerate().map(|(i, [name, desc])| format!("{} = {name} ({desc})", i + 1)).collect();
    format!("{}. {}: {}", v.description, e.description, items.join("; "))
}

/// min and max of a variable's range (FMI 2.0 and 3.0 alike). Overrides take the sentinel -1,
/// outside the range of the value they override: none for them.
pub fn range_attrs(v: &Var) -> String {
    let mut attrs = String::new();
    if let (Some(r), false) = (v.range, matches!(v.binding, Binding::Override { .. })) {
        if r.min.is_finite() {
            write!(attrs, " min=\"{:?}\"", r.min).unwrap();
        }
        if r.max.is_finite() {
            write!(attrs, " max=\"{:?}\"", r.max).unwrap();
        }
    }
    attrs
}

/// One UnitDefinitions/Unit element (the same in FMI 2.0 and 3.0).
pub fn unit(x: &mut String, name: &str, base: &BTreeMap<String, i32>, display: &[(String, f64)]) {
    let base: String = base.iter().map(|(k, e)| format!(" {k}=\"{e}\"")).collect();
    writeln!(x, "    <Unit name=\"{}\">", xml_escape(name)).unwrap();
    writeln!(x, "      <BaseUnit{base}/>").unwrap();
    for (d, factor) in display {
        writeln!(x, "      <DisplayUnit name=\"{}\" factor=\"{factor:?}\"/>", xml_escape(d)).unwrap();
    }
    writeln!(x, "    </Unit>").unwrap();
}

/// LogCategories and DefaultExperiment (the same in FMI 2.0 and 3.0).
pub fn log_categories_and_default_experiment(x: &mut String, src: &Source) {
    writeln!(x, "  <LogCategories>").unwrap();
    for [name, desc] in &src.model.log_categories {
        writeln!(x, "    <Category name=\"{name}\" description=\"{}\"/>", xml_escape(desc)).unwrap();
    }
    writeln!(x, "  </LogCategories>").unwrap();
    writeln!(x, "  <DefaultExperiment startTime=\"0.0\" stopTime=\"10.0\" stepSize=\"0.001\"/>").unwrap();
}

pub fn model_description(src: &Source, vars: &[Var], guid: &str) -> String {
    let m = &src.model;
    let mut x = String::new();
    writeln!(x, "<?xml version=\"1.0\" encoding=\"UTF-8\"?>").unwrap();
    writeln!(
        x,
        "<fmiModelDescription fmiVersion=\"2.0\" modelName=\"{}\" guid=\"{guid}\" description=\"{}\" author=\"{}\" version=\"{}\" generationTool=\"{}\" variableNamingConvention=\"structured\" numberOfEventIndicators=\"0\">",
        xml_escape(&m.model_name), xml_escape(&m.description), xml_escape(&m.author), xml_escape(&m.version), xml_escape(&m.generation_tool)
    )
    .unwrap();
    let capabilities: String = m.co_simulation.iter().map(|[k, v]| format!(" {k}=\"{v}\"")).collect();
    writeln!(x, "  <CoSimulation modelIdentifier=\"{}\"{capabilities}/>", xml_escape(&m.model_identifier)).unwrap();
    writeln!(x, "  <UnitDefinitions>").unwrap();
    for u in &src.unit {
        unit(&mut x, &u.name, &u.base, &u.display);
    }
    writeln!(x, "  </UnitDefinitions>").unwrap();
    log_categories_and_default_experiment(&mut x, src);
    writeln!(x, "  <ModelVariables>").unwrap();
    for (i, v) in vars.iter().enumerate() {
        let initial = match v.causality {
            Causality::Output | Causality::CalculatedParameter => " initial=\"calculated\"",
            _ => "",
        };
        let (element, description) = match v.kind {
            Type::Enumeration => ("Integer", choice_description(src, v)),
            Type::Real => ("Real", v.description.clone()),
            Type::String => ("String", v.description.clone()),
        };
        writeln!(x, "    <!-- index {} -->", i + 1).unwrap();
        writeln!(
            x,
            "    <ScalarVariable name=\"{}\" valueReference=\"{}\" description=\"{}\" causality=\"{}\" variability=\"{}\"{initial}>",
            xml_escape(&v.name), v.vr, xml_escape(&description), v.causality.as_str(), v.variability()
        )
        .unwrap();
        let mut attrs = String::new();
        if v.kind == Type::Enumeration {
            write!(attrs, " min=\"1\" max=\"{}\"", enumeration(src, v).items.len()).unwrap();
        }
        if let Some(u) = &v.unit {
            write!(attrs, " unit=\"{}\"", xml_escape(u)).unwrap();
        }
        if let Some(d) = &v.display_unit {
            write!(attrs, " displayUnit=\"{}\"", xml_escape(d)).unwrap();
        }
        attrs.push_str(&range_attrs(v));
        writeln!(x, "      <{element}{attrs}{}/>", start_attr(v)).unwrap();
        writeln!(x, "    </ScalarVariable>").unwrap();
    }
    writeln!(x, "  </ModelVariables>").unwrap();
    let index_of = |pred: &dyn Fn(&Var) -> bool| -> Vec<String> {
        vars.iter().enumerate().filter(|(_, v)| pred(v)).map(|(i, _)| (i + 1).to_string()).collect()
    };
    let inputs = index_of(&|v| v.causality == Causality::Input);
    let positions = index_of(&|v| v.is_position_input);
    let dependencies = |v: &Var| match v.depends {
        Some(Depends::Inputs) => format!(" dependencies=\"{}\"", inputs.join(" ")),
        Some(Depends::Positions) => format!(" dependencies=\"{}\"", positions.join(" ")),
        Some(Depends::None) => " dependencies=\"\"".to_string(),
        None => panic!("{}: an output without depends", v.name),
    };
    writeln!(x, "  <ModelStructure>").unwrap();
    writeln!(x, "    <Outputs>").unwrap();
    for (i, v) in vars.iter().enumerate().filter(|(_, v)| v.causality == Causality::Output) {
        writeln!(x, "      <Unknown index=\"{}\"{}/>", i + 1, dependencies(v)).unwrap();
    }
    writeln!(x, "    </Outputs>").unwrap();
    // FMI 2.0: the outputs and every calculatedParameter, in index order; a calculated
    // parameter depends on the parameters (no dependencies attribute: on all knowns).
    writeln!(x, "    <InitialUnknowns>").unwrap();
    for (i, v) in vars.iter().enumerate() {
        match v.causality {
            Causality::Output => writeln!(x, "      <Unknown index=\"{}\"{}/>", i + 1, dependencies(v)).unwrap(),
            Causality::CalculatedParameter => writeln!(x, "      <Unknown index=\"{}\"/>", i + 1).unwrap(),
            _ => {}
        }
    }
    writeln!(x, "    </InitialUnknowns>").unwrap();
    writeln!(x, "  </ModelStructure>").unwrap();
    writeln!(x, "</fmiModelDescription>").unwrap();
    x
}
