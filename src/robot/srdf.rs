//! The SRDF subset copac reads: `<disable_collisions link1="a" link2="b"/>`,
//! the pairs of links never checked against each other.
//!
//! A tiny scanner rather than a full XML parser: SRDF files are flat and this
//! is the only element used. Other elements are ignored.

use super::error::RobotError;

/// Link-name pairs whose collisions are not checked.
pub fn parse_disabled_pairs(text: &str, file: &str) -> Result<Vec<(String, String)>, RobotError> {
    let mut pairs = Vec::new();
    let mut rest = text;
    while let Some(start) = rest.find("<disable_collisions") {
        let after = &rest[start..];
        let end = after.find('>').ok_or_else(|| RobotError::Sidecar {
            file: file.to_string(),
            message: format!(
                "unterminated <disable_collisions> element at byte {}",
                text.len() - after.len()
            ),
        })?;
        let element = &after[..end];
        let line = text[..text.len() - after.len()].lines().count() + 1;
        let attr = |name: &str| -> Result<String, RobotError> {
            attribute(element, name).ok_or_else(|| RobotError::Sidecar {
                file: file.to_string(),
                message: format!("line {line}: <disable_collisions> lacks the {name} attribute"),
            })
        };
        pairs.push((attr("link1")?, attr("link2")?));
        rest = &after[end..];
    }
    Ok(pairs)
}

/// The value of `name="…"` (or `'…'`) inside one element's text.
fn attribute(element: &str, name: &str) -> Option<String> {
    let mut search = element;
    while let Some(i) = search.find(name) {
        let before_ok = i == 0 || search[..i].ends_with(char::is_whitespace);
        let after = search[i + name.len()..].trim_start();
        if before_ok {
            if let Some(value) = after.strip_prefix('=') {
                let value = value.trim_start();
                let quote = value.chars().next()?;
                if quote == '"' || quote == '\'' {
                    let body = &value[1..];
                    return body.find(quote).map(|j| body[..j].to_string());
                }
            }
        }
        search = &search[i + name.len()..];
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_pairs_and_reports_missing_attributes() {
        let ok = r#"<robot><disable_collisions link1="a" link2='b' reason="Adjacent"/></robot>"#;
        assert_eq!(
            parse_disabled_pairs(ok, "x.srdf").unwrap(),
            vec![("a".to_string(), "b".to_string())]
        );
        let bad = "<robot>\n<disable_collisions link1=\"a\"/></robot>";
        let e = parse_disabled_pairs(bad, "x.srdf").unwrap_err().to_string();
        assert!(
            e.contains("x.srdf") && e.contains("line 2") && e.contains("link2"),
            "{e}"
        );
    }
}
