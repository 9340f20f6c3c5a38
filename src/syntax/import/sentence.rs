//! Reading one CoPa template sentence.
//!
//! A sentence is lower-cased and cut into tokens (words and numbers; `8cm`
//! becomes `8` `cm`, `end-effector` becomes `end` `effector`, `Point 1's`
//! becomes `point` `1`). Articles are dropped and plural/spelling variants
//! folded (`degrees` → `degree`, `centimeters` → `cm`). The tokens are then
//! matched against small patterns: a word, `a|b` alternatives, a trailing `?`
//! for optional, and the slots `N` (a mark number), `L` (a length with unit)
//! and `A` (an angle; degrees if no unit).

/// One token and where it is in the original text.
#[derive(Clone, Debug, PartialEq)]
pub struct Token {
    pub text: String,
    pub span: std::ops::Range<usize>,
}

/// A value captured by a slot.
#[derive(Clone, Debug, PartialEq)]
pub enum Slot {
    Mark(u32),
    /// Metres, with the text to print (`8 cm`).
    Length(String),
    /// The copa text of the angle (`180 deg`).
    Angle(String),
}

const DROPPED: &[&str] = &["the", "a", "an", "s", "of", "its"];

fn fold(word: &str) -> &str {
    match word {
        "directions" => "direction",
        "degrees" | "deg" | "°" => "degree",
        "centimeters" | "centimeter" | "centimetres" | "centimetre" => "cm",
        "millimeters" | "millimeter" | "millimetres" | "millimetre" => "mm",
        "meters" | "meter" | "metres" | "metre" => "m",
        "radians" | "radian" => "rad",
        "downwards" => "downward",
        "upwards" => "upward",
        "backwards" => "backward",
        "vectors" => "vector",
        "points" => "points",
        "endeffector" => "end_effector",
        other => other,
    }
}

/// Tokenizes a sentence at `offset` in the whole text.
pub fn tokens(sentence: &str, offset: usize) -> Vec<Token> {
    let mut out = Vec::new();
    let mut chars = sentence.char_indices().peekable();
    while let Some(&(i, c)) = chars.peek() {
        if c.is_ascii_digit() || (c == '.' && next_is_digit(sentence, i)) {
            let start = i;
            let end = take_number(&mut chars, sentence, i);
            out.push(Token {
                text: sentence[start..end].to_string(),
                span: offset + start..offset + end,
            });
        } else if c.is_alphabetic() {
            let start = i;
            let mut end = i;
            while let Some(&(j, d)) = chars.peek() {
                if d.is_alphabetic() {
                    end = j + d.len_utf8();
                    chars.next();
                } else {
                    break;
                }
            }
            let word = sentence[start..end].to_lowercase();
            let word = fold(&word).to_string();
            if !DROPPED.contains(&word.as_str()) {
                out.push(Token {
                    text: word,
                    span: offset + start..offset + end,
                });
            }
        } else if c == '°' {
            out.push(Token {
                text: "degree".into(),
                span: offset + i..offset + i + c.len_utf8(),
            });
            chars.next();
        } else if c == '-' && next_is_digit(sentence, i) && starts_value(&out) {
            // A sign belongs to the number that follows.
            chars.next();
            if let Some(&(j, _)) = chars.peek() {
                let end = take_number(&mut chars, sentence, j);
                out.push(Token {
                    text: format!("-{}", &sentence[j..end]),
                    span: offset + i..offset + end,
                });
            }
        } else {
            chars.next();
        }
    }
    out
}

/// Consumes digits and decimal points from `chars`; returns the end offset.
fn take_number(
    chars: &mut std::iter::Peekable<std::str::CharIndices<'_>>,
    sentence: &str,
    start: usize,
) -> usize {
    let mut end = start;
    while let Some(&(j, d)) = chars.peek() {
        if d.is_ascii_digit() || (d == '.' && next_is_digit(sentence, j)) {
            end = j + d.len_utf8();
            chars.next();
        } else {
            break;
        }
    }
    end
}

fn starts_value(prev: &[Token]) -> bool {
    prev.last().is_none_or(|t| {
        matches!(t.text.as_str(), "rotates" | "rotate" | "by" | "is" | "move")
            || t.text.chars().all(char::is_alphabetic)
    })
}

fn next_is_digit(s: &str, i: usize) -> bool {
    s[i + 1..]
        .chars()
        .next()
        .is_some_and(|c| c.is_ascii_digit())
}

fn is_number(t: &str) -> bool {
    let body = t.strip_prefix('-').unwrap_or(t);
    !body.is_empty() && body.parse::<f64>().is_ok()
}

/// Matches `tokens` against `pattern`; on success, the slot values in order.
pub fn matches(pattern: &str, tokens: &[Token]) -> Option<Vec<Slot>> {
    let pat: Vec<&str> = pattern.split_whitespace().collect();
    let mut slots = Vec::new();
    if go(&pat, tokens, &mut slots) {
        Some(slots)
    } else {
        None
    }
}

fn go(pat: &[&str], toks: &[Token], slots: &mut Vec<Slot>) -> bool {
    let Some((&p, rest)) = pat.split_first() else {
        return toks.is_empty();
    };
    let text = |k: usize| toks.get(k).map(|t| t.text.as_str());
    match p {
        "N" => {
            let Some(n) = text(0).and_then(|t| t.parse::<u32>().ok()) else {
                return false;
            };
            slots.push(Slot::Mark(n));
            go_or_pop(rest, &toks[1..], slots)
        }
        "L" => {
            let (Some(num), Some(unit)) = (text(0), text(1)) else {
                return false;
            };
            if !is_number(num) || !matches!(unit, "cm" | "mm" | "m") {
                return false;
            }
            slots.push(Slot::Length(format!("{num} {unit}")));
            go_or_pop(rest, &toks[2..], slots)
        }
        "A" => {
            let Some(num) = text(0).filter(|t| is_number(t)) else {
                return false;
            };
            let (unit, used) = match text(1) {
                Some("degree") => ("deg", 2),
                Some("rad") => ("rad", 2),
                _ => ("deg", 1),
            };
            slots.push(Slot::Angle(format!("{num} {unit}")));
            go_or_pop(rest, &toks[used..], slots)
        }
        _ => {
            let (alts, optional) = match p.strip_suffix('?') {
                Some(a) => (a, true),
                None => (p, false),
            };
            let here = text(0).is_some_and(|t| alts.split('|').any(|a| a == t));
            if here && go(rest, &toks[1..], slots) {
                return true;
            }
            optional && go(rest, toks, slots)
        }
    }
}

fn go_or_pop(rest: &[&str], toks: &[Token], slots: &mut Vec<Slot>) -> bool {
    if go(rest, toks, slots) {
        true
    } else {
        slots.pop();
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn toks(s: &str) -> Vec<String> {
        tokens(s, 0).into_iter().map(|t| t.text).collect()
    }

    #[test]
    fn numbers_and_units_split() {
        assert_eq!(
            toks("Point 3 is 8cm above"),
            ["point", "3", "is", "8", "cm", "above"]
        );
        assert_eq!(toks("Point 1's current"), ["point", "1", "current"]);
        assert_eq!(
            toks("End-effector rotates 180°"),
            ["end", "effector", "rotates", "180", "degree"]
        );
    }

    #[test]
    fn pattern_slots() {
        let t = tokens("point 3 is 8.5 cm above table surface", 0);
        assert_eq!(
            matches("point N is L above table surface|plane?", &t),
            Some(vec![Slot::Mark(3), Slot::Length("8.5 cm".into())])
        );
        assert_eq!(matches("point N is L below table", &t), None);
    }
}
