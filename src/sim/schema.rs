//! The emitted JSON Schemas as client generators and their readers need them
//! (`api/scenario.schema.json`, the schemas of `api/openapi.json`). Only the schema text
//! changes; what serde accepts stays as the derives say.
//!
//! - A `oneOf` whose branches are all string `const`s (what schemars emits for a unit enum whose
//!   variants carry docs) becomes `{"type": "string", "enum": [...]}`; the branch docs move into
//!   the description as a list, one line per value.
//! - Every other inline `oneOf` branch gets a `title` from its tag: the `const` of an internally
//!   tagged enum's tag property, the single key of an externally tagged variant, or the branch's
//!   own `const`, after the enum's name: generators then name it `MotionStatic`, not
//!   `MotionSpecType0`.
//! - A lone string `const` branch of a mixed `oneOf` (`"paper"` beside `{"per_segment": n}`)
//!   becomes a one-value `enum`: openapi-python-client 0.29 parses a `const` branch by raising
//!   when it does not match instead of trying the next branch, an `enum` branch by trying it.
//! - Descriptions lose what only a reader of the Rust source can follow: intra-doc links become
//!   code spans (paths shortened to their last segment), and parentheticals that only point into
//!   the code (`planner::guard`) or the design notes (DESIGN §2) are dropped.
//!
//! Every rewrite is idempotent, so a schema may be tidied twice.

use serde_json::{Map, Value};

/// Rewrites every schema inside `value` (a root schema with its `$defs`, or a whole OpenAPI
/// document) for clients. A visitor over the finished document rather than a schemars transform,
/// because a branch's title names its enum (`MotionStatic`), and only the `$defs` or
/// `components.schemas` key holding the enum knows that name.
pub fn tidy(value: &mut Value) {
    match value {
        Value::Object(object) => tidy_object(object, None),
        Value::Array(items) => items.iter_mut().for_each(tidy),
        _ => {}
    }
}

/// `name` is the schema's own name when `object` is a named definition.
fn tidy_object(object: &mut Map<String, Value>, name: Option<&str>) {
    if let Some(Value::String(text)) = object.get_mut("description") {
        *text = for_users(text);
    }
    collapse_string_consts(object);
    title_branches(object, name);
    const_branches_to_enums(object);
    for (key, child) in object.iter_mut() {
        match (key.as_str(), child) {
            // Data, not schemas: leave examples and defaults exactly as written.
            ("default" | "example" | "examples" | "const" | "enum", _) => {}
            ("$defs" | "definitions" | "schemas", Value::Object(named)) => {
                for (name, schema) in named.iter_mut() {
                    match schema {
                        Value::Object(schema) => tidy_object(schema, Some(name)),
                        other => tidy(other),
                    }
                }
            }
            (_, child) => tidy(child),
        }
    }
}

/// `oneOf: [{const: "a", description: …}, …]` → `type: string, enum: ["a", …]`.
fn collapse_string_consts(object: &mut Map<String, Value>) {
    let Some(Value::Array(branches)) = object.get("oneOf") else {
        return;
    };
    let mut values = Vec::with_capacity(branches.len());
    let mut lines = Vec::new();
    for branch in branches {
        let Some(branch) = branch.as_object() else {
            return;
        };
        let plain = branch
            .keys()
            .all(|k| matches!(k.as_str(), "const" | "type" | "description" | "title"));
        let typed_string = branch.get("type").is_none_or(|t| t == "string");
        let Some(Value::String(value)) = branch.get("const") else {
            return;
        };
        if !plain || !typed_string {
            return;
        }
        values.push(Value::String(value.clone()));
        if let Some(Value::String(doc)) = branch.get("description") {
            let doc = for_users(doc)
                .split_whitespace()
                .collect::<Vec<_>>()
                .join(" ");
            lines.push(format!("- `{value}`: {doc}"));
        }
    }
    if values.is_empty() {
        return;
    }
    object.remove("oneOf");
    object.insert("type".into(), Value::String("string".into()));
    object.insert("enum".into(), Value::Array(values));
    if !lines.is_empty() {
        let list = lines.join("\n");
        let description = match object.get("description").and_then(Value::as_str) {
            Some(head) if !head.is_empty() => format!("{head}\n\n{list}"),
            _ => list,
        };
        object.insert("description".into(), Value::String(description));
    }
}

/// Gives each untitled inline branch of a `oneOf` a title from its tag, prefixed with the enum's
/// name less its `Spec` (`MotionSpec` + `static` → `MotionStatic`): generators use titles as
/// global class names, and a bare `Twist` would read as a twist, not as a kind of motion.
fn title_branches(object: &mut Map<String, Value>, name: Option<&str>) {
    let Some(Value::Array(branches)) = object.get_mut("oneOf") else {
        return;
    };
    let prefix = name.map_or("", |n| n.strip_suffix("Spec").unwrap_or(n));
    for branch in branches.iter_mut().filter_map(Value::as_object_mut) {
        if branch.contains_key("title") || !needs_title(branch) {
            continue;
        }
        if let Some(tag) = branch_tag(branch) {
            let title = format!("{prefix}{}", pascal_case(&tag));
            branch.insert("title".into(), Value::String(title));
        }
    }
}

/// `oneOf: [{type: string, const: "paper"}, {…}]` → the first branch `{type: string, enum:
/// ["paper"]}` (after [`title_branches`], which names it from its `const`).
fn const_branches_to_enums(object: &mut Map<String, Value>) {
    let Some(Value::Array(branches)) = object.get_mut("oneOf") else {
        return;
    };
    for branch in branches.iter_mut().filter_map(Value::as_object_mut) {
        let typed_string = branch.get("type").is_none_or(|t| t == "string");
        if typed_string && let Some(value @ Value::String(_)) = branch.remove("const") {
            branch.insert("type".into(), Value::String("string".into()));
            branch.insert("enum".into(), Value::Array(vec![value]));
        }
    }
}

/// Whether generators would invent a name for this branch: not for a `$ref` (named by its
/// target) nor for the `null` of an optional value.
pub fn needs_title(branch: &Map<String, Value>) -> bool {
    !branch.contains_key("$ref") && branch.get("type") != Some(&Value::String("null".into()))
}

/// The serde tag a branch stands for, if it has one.
fn branch_tag(branch: &Map<String, Value>) -> Option<String> {
    if let Some(Value::String(value)) = branch.get("const") {
        return Some(value.clone());
    }
    let properties = branch.get("properties")?.as_object()?;
    let required: Vec<&str> = branch
        .get("required")
        .and_then(Value::as_array)
        .map(|r| r.iter().filter_map(Value::as_str).collect())
        .unwrap_or_default();
    // Internally tagged: a required property fixed to one string.
    for (name, property) in properties {
        if let Some(Value::String(value)) = property.get("const")
            && required.contains(&name.as_str())
        {
            return Some(value.clone());
        }
    }
    // Externally tagged: `{"variant": …}`.
    match (properties.len(), required.as_slice()) {
        (1, [only]) if properties.contains_key(*only) => Some((*only).to_string()),
        _ => None,
    }
}

/// `per_segment` → `PerSegment`.
fn pascal_case(tag: &str) -> String {
    tag.split(['_', '-', ' '])
        .filter(|w| !w.is_empty())
        .map(|w| {
            let mut chars = w.chars();
            chars.next().map_or_else(String::new, |first| {
                first.to_uppercase().chain(chars).collect::<String>()
            })
        })
        .collect()
}

/// A doc comment as a user of the API should read it.
pub fn for_users(text: &str) -> String {
    let text = unlink(text);
    let text = drop_internal_parentheticals(&text);
    shorten_code_paths(&text)
}

/// `` [`a::B`](target) `` and `` [`a::B`] `` → `` `a::B` `` (web links are kept).
fn unlink(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(start) = rest.find("[`") {
        out.push_str(&rest[..start]);
        let after = &rest[start + 2..];
        let Some(end) = after.find("`]") else {
            out.push_str(&rest[start..]);
            return out;
        };
        let inner = &after[..end];
        let mut tail = &after[end + 2..];
        if let Some(target) = tail.strip_prefix('(')
            && let Some(close) = target.find(')')
        {
            if target.starts_with("http") {
                // A web link: keep it whole.
                out.push_str(&rest[start..start + 2 + end + 2 + 1 + close + 1]);
                rest = &target[close + 1..];
                continue;
            }
            tail = &target[close + 1..];
        }
        out.push('`');
        out.push_str(inner);
        out.push('`');
        rest = tail;
    }
    out.push_str(rest);
    out
}

/// Whether one item of a parenthetical only points into the source or the design notes.
fn is_internal_reference(item: &str) -> bool {
    let item = item.trim();
    let item = item.strip_prefix("see ").unwrap_or(item);
    if item.starts_with("DESIGN §") || item.starts_with("DESIGN.md") {
        return true;
    }
    item.strip_prefix('`')
        .and_then(|i| i.strip_suffix('`'))
        .is_some_and(|code| code.contains("::") && !code.contains(' '))
}

/// `"(DESIGN §2, paper 26–29)"` → `"(paper 26–29)"`; `" (`planner::guard`)"` → `""`.
fn drop_internal_parentheticals(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(open) = rest.find('(') {
        out.push_str(&rest[..open]);
        let Some(close) = matching_paren(&rest[open..]) else {
            out.push_str(&rest[open..]);
            return out;
        };
        let inner = &rest[open + 1..open + close];
        let items: Vec<&str> = inner.split([',', ';']).collect();
        let kept: Vec<&str> = items
            .iter()
            .copied()
            .filter(|i| !is_internal_reference(i))
            .collect();
        if kept.len() == items.len() {
            out.push('(');
            out.push_str(&drop_internal_parentheticals(inner));
            out.push(')');
        } else if kept.is_empty() {
            // The whole parenthetical goes, with the space before it.
            let trimmed = out.trim_end().len();
            out.truncate(trimmed);
        } else {
            let kept: Vec<&str> = kept.iter().map(|i| i.trim()).collect();
            out.push('(');
            out.push_str(&kept.join(", "));
            out.push(')');
        }
        rest = &rest[open + close + 1..];
    }
    out.push_str(rest);
    out
}

/// The offset of the `)` closing the `(` that `text` starts with.
fn matching_paren(text: &str) -> Option<usize> {
    let mut depth = 0usize;
    for (i, c) in text.char_indices() {
        match c {
            '(' => depth += 1,
            ')' => {
                depth = depth.checked_sub(1)?;
                if depth == 0 {
                    return Some(i);
                }
            }
            _ => {}
        }
    }
    None
}

/// `` `crate::planner::safety::SafetyState` `` → `` `SafetyState` ``.
fn shorten_code_paths(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for (i, part) in text.split('`').enumerate() {
        if i > 0 {
            out.push('`');
        }
        let is_path = i % 2 == 1
            && part.contains("::")
            && part
                .chars()
                .all(|c| c.is_alphanumeric() || matches!(c, '_' | ':' | '(' | ')'));
        match part.rsplit("::").next() {
            Some(last) if is_path => out.push_str(last),
            _ => out.push_str(part),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn string_consts_become_an_enum_with_their_docs() {
        let mut schema = json!({"description": "How.", "oneOf": [
            {"type": "string", "const": "exact", "description": "Exactly\nso."},
            {"type": "string", "const": "euler"}
        ]});
        tidy(&mut schema);
        assert_eq!(
            schema,
            json!({"description": "How.\n\n- `exact`: Exactly so.", "type": "string",
                   "enum": ["exact", "euler"]})
        );
        let again = schema.clone();
        tidy(&mut schema);
        assert_eq!(schema, again);
    }

    #[test]
    fn mixed_branches_stay_a_one_of_with_titles() {
        let mut schema = json!({"$defs": {"SamplingSpec": {"oneOf": [
            {"type": "string", "const": "paper"},
            {"type": "object", "properties": {"per_segment": {"type": "integer"}},
             "required": ["per_segment"]},
            {"type": "object", "properties": {"type": {"type": "string", "const": "free_floating"},
             "x": {}}, "required": ["type"]},
            {"$ref": "#/$defs/Pose"},
            {"type": "null"}
        ]}}});
        tidy(&mut schema);
        let titles: Vec<_> = schema["$defs"]["SamplingSpec"]["oneOf"]
            .as_array()
            .unwrap()
            .iter()
            .map(|b| b.get("title").and_then(Value::as_str))
            .collect();
        assert_eq!(
            titles,
            [
                Some("SamplingPaper"),
                Some("SamplingPerSegment"),
                Some("SamplingFreeFloating"),
                None,
                None
            ]
        );
        assert_eq!(
            schema["$defs"]["SamplingSpec"]["oneOf"][0],
            json!({"type": "string", "enum": ["paper"], "title": "SamplingPaper"})
        );
        let again = schema.clone();
        tidy(&mut schema);
        assert_eq!(schema, again);
    }

    #[test]
    fn descriptions_lose_references_into_the_code() {
        let cases = [
            (
                "[`crate::planner::safety::SafetyState`] as JSON.",
                "`SafetyState` as JSON.",
            ),
            ("Predicted ahead (DESIGN §2).", "Predicted ahead."),
            ("At t (DESIGN §2, paper 26–29).", "At t (paper 26–29)."),
            ("Dampers (`planner::guard`); alarm", "Dampers; alarm"),
            ("Bounds\n(`planner::guard`, `planner::safety`).", "Bounds."),
            (
                "Order of [`Simulation::names`](super::Simulation::names).",
                "Order of `names`.",
            ),
            ("Over [t, t + Δt] (m/s).", "Over [t, t + Δt] (m/s)."),
            ("Id `[A-Za-z]{1,64}` [31].", "Id `[A-Za-z]{1,64}` [31]."),
            (
                "See [`docs`](https://example.org/a).",
                "See [`docs`](https://example.org/a).",
            ),
        ];
        for (text, want) in cases {
            assert_eq!(for_users(text), want, "{text}");
            assert_eq!(for_users(want), want, "idempotent: {want}");
        }
    }
}
