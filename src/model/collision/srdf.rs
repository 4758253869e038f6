//! The `<disable_collisions>` elements of an SRDF (MoveIt's semantic robot description).

use crate::model::error::ModelError;

/// The `[link1, link2]` of every `<disable_collisions>` directly under `<robot>`.
pub(super) fn disabled_pairs(text: &str) -> Result<Vec<[String; 2]>, ModelError> {
    let doc = roxmltree::Document::parse(text).map_err(|e| ModelError::Srdf(e.to_string()))?;
    let root = doc.root_element();
    if !root.has_tag_name("robot") {
        return Err(ModelError::Srdf(format!(
            "the root element is <{}>, expected <robot>",
            root.tag_name().name()
        )));
    }
    root.children()
        .filter(|n| n.has_tag_name("disable_collisions"))
        .enumerate()
        .map(|(i, n)| {
            let attribute = |name| {
                n.attribute(name).map(str::to_owned).ok_or_else(|| {
                    ModelError::Srdf(format!(
                        "<disable_collisions> {} (line {}) has no {name} attribute",
                        i + 1,
                        doc.text_pos_at(n.range().start).row
                    ))
                })
            };
            Ok([attribute("link1")?, attribute("link2")?])
        })
        .collect()
}
