//! Text in the SVG figures without a font at hand: a conservative width estimate, and the
//! wrapping and truncation that keep a piece of text within a width.
//!
//! The figures name `sans-serif` and embed no font, so the renderer picks one (librsvg on Debian:
//! DejaVu Sans, among the widest common sans faces). [`text_width_px`] sums per-character
//! advances that are at least DejaVu Sans's (in em):
//!
//! ```text
//! i l j 0.28   space . , : ; ' | / ! 0.34   f t r ( ) [ ] - 0.42   _ 0.5
//! digits and other lower case 0.64 (DejaVu ≤ 0.635)   w 0.82   m 0.98
//! upper case 0.80 (DejaVu ≤ 0.787)   M 0.87   W 0.99   other ASCII 0.84   @ % 1.0
//! combining marks (θ̇'s dot) 0   any other character 1.0
//! ```
//!
//! then adds 5 %, so a narrower face (Liberation Sans, Arial) only leaves more room.

/// Advance of one character, in em (see the module table).
fn advance_em(c: char) -> f64 {
    match c {
        '\u{0300}'..='\u{036F}' => 0.0,
        'i' | 'l' | 'j' => 0.28,
        ' ' | '.' | ',' | ':' | ';' | '\'' | '|' | '/' | '!' => 0.34,
        'f' | 't' | 'r' | '(' | ')' | '[' | ']' | '-' => 0.42,
        '_' => 0.5,
        'w' => 0.82,
        'm' => 0.98,
        'M' => 0.87,
        'W' => 0.99,
        '@' | '%' => 1.0,
        'a'..='z' | '0'..='9' => 0.64,
        'A'..='Z' => 0.80,
        c if c.is_ascii() => 0.84,
        _ => 1.0,
    }
}

/// Width of `s` at `font_size` px, never less than a DejaVu Sans rendering's.
pub fn text_width_px(s: &str, font_size: f64) -> f64 {
    1.05 * font_size * s.chars().map(advance_em).sum::<f64>()
}

/// `s` cut so that it fits `max_px` at `font_size`, with "…" where it was cut.
pub fn truncate_to(s: &str, font_size: f64, max_px: f64) -> String {
    if text_width_px(s, font_size) <= max_px {
        return s.to_string();
    }
    let room = max_px - text_width_px("…", font_size);
    let mut out = String::new();
    let mut used = 0.0;
    for c in s.chars() {
        let w = 1.05 * font_size * advance_em(c);
        if used + w > room {
            break;
        }
        used += w;
        out.push(c);
    }
    out.push('…');
    out
}

/// `s` broken into at most `max_lines` lines that each fit `max_px` at `font_size`: at spaces
/// where it can, inside a word that is too long by itself; the last line truncated ("…") if
/// the text needs more.
pub fn wrap_to(s: &str, font_size: f64, max_px: f64, max_lines: usize) -> Vec<String> {
    let fits = |t: &str| text_width_px(t, font_size) <= max_px;
    let mut lines: Vec<String> = Vec::new();
    let mut line = String::new();
    for word in s.split(' ').filter(|w| !w.is_empty()) {
        let joined = if line.is_empty() {
            word.to_string()
        } else {
            format!("{line} {word}")
        };
        if fits(&joined) {
            line = joined;
            continue;
        }
        if !line.is_empty() {
            lines.push(std::mem::take(&mut line));
        }
        // The word alone: broken into pieces that fit.
        for c in word.chars() {
            line.push(c);
            if !fits(&line) && line.chars().count() > 1 {
                line.pop();
                lines.push(std::mem::take(&mut line));
                line.push(c);
            }
        }
    }
    if !line.is_empty() || lines.is_empty() {
        lines.push(line);
    }
    let max_lines = max_lines.max(1);
    if lines.len() > max_lines {
        let rest = lines.split_off(max_lines - 1).join(" ");
        lines.push(truncate_to(&rest, font_size, max_px));
    }
    lines
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn widths_are_at_least_dejavu_sans() {
        // DejaVu Sans advances (units of 2048 per em): "sphere, no avoidance" is 22 059 units.
        let dejavu = 22_059.0 / 2048.0 * 12.0;
        assert!(text_width_px("sphere, no avoidance", 12.0) >= dejavu);
        // A combining dot adds nothing; θ itself counts as a full em.
        assert_eq!(text_width_px("θ̇1", 12.0), text_width_px("θ1", 12.0));
        assert_eq!(text_width_px("", 12.0), 0.0);
    }

    #[test]
    fn wrapped_lines_fit_and_keep_the_words() {
        let s = "a_rather_long_obstacle_identifier_0123456789, no avoidance";
        let lines = wrap_to(s, 12.0, 150.0, 5);
        assert!(lines.len() > 1, "{lines:?}");
        assert!(
            lines.iter().all(|l| text_width_px(l, 12.0) <= 150.0),
            "{lines:?}"
        );
        assert_eq!(lines.concat().replace(' ', ""), s.replace(' ', ""));
        assert_eq!(
            wrap_to("sphere", 12.0, 150.0, 3),
            vec!["sphere".to_string()]
        );
        // Too many lines: the last one is truncated, and still fits.
        let lines = wrap_to(&"word ".repeat(40), 12.0, 60.0, 2);
        assert_eq!(lines.len(), 2);
        assert!(lines[1].ends_with('…') && text_width_px(&lines[1], 12.0) <= 60.0);
        // Degenerate input never panics.
        assert_eq!(wrap_to("", 12.0, 60.0, 0), vec![String::new()]);
        let _ = wrap_to("W", 12.0, 1.0, 1);
        assert!(text_width_px(&truncate_to("abcdef", 12.0, 30.0), 12.0) <= 30.0);
    }
}
