//! Reads what a host needs from a modelDescription.xml: the GUID and each ScalarVariable's
//! attributes and those of its type element. A reader of the documented format (attributes
//! in any order, on any lines, the five XML entities), not of one writer's layout.

/// The FMI base type of a variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Type {
    Real,
    Integer,
    Boolean,
    String,
}

/// A `<ScalarVariable>` as the XML declares it.
#[derive(Clone, Debug)]
pub struct Var {
    pub name: String,
    pub vr: u32,
    pub ty: Type,
    pub causality: String,
    pub variability: String,
    pub initial: Option<String>,
    pub unit: Option<String>,
    pub start: Option<String>,
    pub min: Option<f64>,
    pub max: Option<f64>,
}

impl Var {
    /// Whether fmi2SetXXX may set it before initialisation (FMI 2.0.4, section 2.2.7: inputs,
    /// and variables with `initial` exact or approx; parameters default to exact).
    pub fn settable(&self) -> bool {
        self.causality == "input"
            || self.causality == "parameter"
            || matches!(self.initial.as_deref(), Some("exact") | Some("approx"))
    }
}

pub struct ModelDescription {
    pub model_identifier: String,
    pub guid: String,
    pub vars: Vec<Var>,
}

/// The attributes of a tag, `s` starting just after its name; and the text after the tag.
fn attributes(mut s: &str) -> (Vec<(String, String)>, &str) {
    let mut out = Vec::new();
    loop {
        s = s.trim_start();
        if let Some(rest) = s.strip_prefix("/>").or_else(|| s.strip_prefix('>')) {
            return (out, rest);
        }
        let eq = s.find('=').expect("attribute without =");
        let key = s[..eq].trim().to_string();
        let after = s[eq + 1..].trim_start();
        let quote = after.chars().next().expect("attribute value");
        let end = after[1..].find(quote).expect("closing quote") + 1;
        out.push((key, unescape(&after[1..end])));
        s = &after[end + 1..];
    }
}

fn unescape(s: &str) -> String {
    s.replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&quot;", "\"")
        .replace("&apos;", "'")
        .replace("&amp;", "&")
}

fn get(attrs: &[(String, String)], key: &str) -> Option<String> {
    attrs.iter().find(|(k, _)| k == key).map(|(_, v)| v.clone())
}

/// Drops `<!-- ... -->` comments.
fn strip_comments(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut s = text;
    while let Some(i) = s.find("<!--") {
        out.push_str(&s[..i]);
        let end = s[i..].find("-->").expect("comment end");
        s = &s[i + end + 3..];
    }
    out.push_str(s);
    out
}

pub fn parse(text: &str) -> ModelDescription {
    let text = strip_comments(text);
    let root = text
        .find("<fmiModelDescription")
        .expect("fmiModelDescription");
    let (attrs, _) = attributes(&text[root + "<fmiModelDescription".len()..]);
    let cs = text.find("<CoSimulation").expect("CoSimulation");
    let (cs_attrs, _) = attributes(&text[cs + "<CoSimulation".len()..]);
    let mut vars = Vec::new();
    let mut s = text.as_str();
    while let Some(i) = s.find("<ScalarVariable") {
        let (sv, rest) = attributes(&s[i + "<ScalarVariable".len()..]);
        let open = rest.find('<').expect("type element");
        let name_end = rest[open + 1..]
            .find(|c: char| c.is_whitespace() || c == '/' || c == '>')
            .expect("type element name")
            + open
            + 1;
        let ty = match &rest[open + 1..name_end] {
            "Real" => Type::Real,
            "Integer" | "Enumeration" => Type::Integer,
            "Boolean" => Type::Boolean,
            "String" => Type::String,
            other => panic!("unknown type element {other}"),
        };
        let (te, rest) = attributes(&rest[name_end..]);
        let num = |k: &str| get(&te, k).map(|x| x.parse::<f64>().expect("a number"));
        vars.push(Var {
            name: get(&sv, "name").expect("name"),
            vr: get(&sv, "valueReference")
                .expect("valueReference")
                .parse()
                .expect("an unsigned valueReference"),
            ty,
            causality: get(&sv, "causality").unwrap_or_else(|| "local".into()),
            variability: get(&sv, "variability").unwrap_or_else(|| "continuous".into()),
            initial: get(&sv, "initial"),
            unit: get(&te, "unit"),
            start: get(&te, "start"),
            min: num("min"),
            max: num("max"),
        });
        s = rest;
    }
    ModelDescription {
        model_identifier: get(&cs_attrs, "modelIdentifier").expect("modelIdentifier"),
        guid: get(&attrs, "guid").expect("guid"),
        vars,
    }
}
