//! `GET /examples[/{name}]`: the scenarios of `api/examples/`, built into the binary.
//!
//! The top-level files and those of each subfolder (a *group*: `adversarial/`) are listed; names
//! are file names without `.json`, unique across groups, so `/examples/{name}` needs no group
//! (which keeps the clients written before groups existed working).

use axum::extract::Path;
use axum::http::header;
use axum::response::{IntoResponse, Response};
use include_dir::{Dir, File, include_dir};
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;

use crate::server::AppState;
use crate::server::error::{ApiError, ErrorBody, Json};
use crate::server::types::{ExampleInfo, ExampleList};
use crate::sim::Scenario;

static EXAMPLES: Dir<'static> = include_dir!("$CARGO_MANIFEST_DIR/api/examples");

/// Every example file with its group (`None` for the top level), top level first.
fn example_files() -> impl Iterator<Item = (Option<&'static str>, &'static File<'static>)> {
    let top = EXAMPLES.files().map(|f| (None, f));
    let groups = EXAMPLES.dirs().flat_map(|d| {
        let group = d.path().file_name().and_then(|n| n.to_str());
        d.files().map(move |f| (group, f))
    });
    top.chain(groups)
        .filter(|(_, f)| f.path().extension().is_some_and(|e| e == "json"))
}

/// The file name without `.json`.
fn stem(f: &'static File<'static>) -> Option<&'static str> {
    f.path().file_name()?.to_str()?.strip_suffix(".json")
}

/// The text of a built-in example by name (file name without `.json`, in any group), with a
/// URDF it names as `arm.urdf.file` (beside it) read into `arm.urdf.inline`, as
/// `nullspace simulate` does: what the server answers is a scenario it takes.
pub fn example_text(name: &str) -> Option<String> {
    if name.contains('/') {
        return None;
    }
    let (_, file) = example_files().find(|(_, f)| stem(f) == Some(name))?;
    let text = file.contents_utf8()?;
    let mut doc: serde_json::Value = serde_json::from_str(text).ok()?;
    let Some(urdf) = doc.pointer_mut("/arm/urdf").and_then(|u| u.as_object_mut()) else {
        return Some(text.to_string());
    };
    let Some(serde_json::Value::String(relative)) = urdf.remove("file") else {
        return Some(text.to_string());
    };
    let path = file.path().parent()?.join(relative);
    let inline = EXAMPLES.get_file(path)?.contents_utf8()?;
    urdf.insert("inline".into(), inline.into());
    serde_json::to_string_pretty(&doc).ok()
}

/// Every built-in example: the top level first, then each group, sorted by name within each.
pub fn example_list() -> Vec<ExampleInfo> {
    let mut out: Vec<ExampleInfo> = example_files()
        .filter_map(|(group, f)| {
            let doc = serde_json::from_str::<serde_json::Value>(f.contents_utf8()?).ok()?;
            let text = |key: &str| doc.get(key)?.as_str().map(str::to_string);
            Some(ExampleInfo {
                name: stem(f)?.to_string(),
                title: text("name")?,
                description: text("description"),
                group: group.map(str::to_string),
            })
        })
        .collect();
    out.sort_by(|a, b| (&a.group, &a.name).cmp(&(&b.group, &b.name)));
    out
}

/// The routes of this module.
pub fn router() -> OpenApiRouter<AppState> {
    OpenApiRouter::new()
        .routes(routes!(list))
        .routes(routes!(get))
}

/// Lists the built-in example scenarios.
#[utoipa::path(
    get, path = "/examples", operation_id = "list_examples", tag = "examples",
    responses(
        (status = 200, description = "The examples", body = ExampleList),
        (status = 401, description = "Token missing or wrong", body = ErrorBody),
    ),
    security((), ("bearer" = []))
)]
pub async fn list() -> Json<ExampleList> {
    Json(ExampleList {
        examples: example_list(),
    })
}

/// One built-in example scenario.
#[utoipa::path(
    get, path = "/examples/{name}", operation_id = "get_example", tag = "examples",
    params(("name" = String, Path, description = "e.g. paper-5-2")),
    responses(
        (status = 200, description = "The scenario", body = Scenario),
        (status = 401, description = "Token missing or wrong", body = ErrorBody),
        (status = 404, description = "No such example", body = ErrorBody),
    ),
    security((), ("bearer" = []))
)]
pub async fn get(Path(name): Path<String>) -> Result<Response, ApiError> {
    let text = example_text(&name)
        .ok_or_else(|| ApiError::NotFound(format!("no example named {name:?}")))?;
    Ok(([(header::CONTENT_TYPE, "application/json")], text).into_response())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_unique_across_groups() {
        let list = example_list();
        let mut names: Vec<_> = list.iter().map(|e| e.name.as_str()).collect();
        names.sort_unstable();
        let n = names.len();
        names.dedup();
        assert_eq!(names.len(), n, "two examples share a name: {list:?}");
    }

    #[test]
    fn adversarial_group_is_listed_and_fetchable() {
        let list = example_list();
        let first_grouped = list.iter().position(|e| e.group.is_some());
        assert!(
            list.iter()
                .skip(first_grouped.unwrap_or(0))
                .all(|e| e.group.is_some()),
            "top level first: {list:?}"
        );
        let adv = list
            .iter()
            .find(|e| e.name == "back-and-forth")
            .expect("adversarial/back-and-forth.json listed");
        assert_eq!(adv.group.as_deref(), Some("adversarial"));
        assert!(adv.description.as_deref().is_some_and(|d| !d.is_empty()));
        assert!(example_text("back-and-forth").is_some());
        assert!(example_text("paper-5-2").is_some());
        assert!(example_text("adversarial/back-and-forth").is_none());
        let panda: serde_json::Value =
            serde_json::from_str(&example_text("panda").unwrap()).unwrap();
        assert!(panda["arm"]["urdf"]["file"].is_null());
        assert!(
            panda["arm"]["urdf"]["inline"]
                .as_str()
                .unwrap()
                .contains("<robot")
        );
        let top = list
            .iter()
            .find(|e| e.name == "paper-5-2")
            .expect("paper-5-2");
        assert_eq!(top.group, None);
    }
}
