//! One table model for every page the report is shown on: a table is built once (its
//! cells already formatted, so every page shows the same digits) and rendered to
//! Markdown (`report.md`), HTML (`report.html`) and plain aligned text (the terminal).

use crate::xml::escape;
use std::fmt::Write;

/// How a column's cells are laid out.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ColumnKind {
    /// The row's name: left-aligned.
    Label,
    /// A number (or a range of numbers): right-aligned.
    Number,
    /// A sentence (how a value was obtained): left-aligned, small, and left out of the
    /// terminal, where it would stretch every row to its length.
    Prose,
}

/// A column: its name, the unit of its values (if the column has one of its own) and its
/// layout.
#[derive(Debug, Clone, PartialEq)]
pub struct Column {
    /// Name as shown in the header.
    pub name: String,
    /// Unit of the column's values, shown after the name in parentheses.
    pub unit: Option<String>,
    /// Layout.
    pub kind: ColumnKind,
}

impl Column {
    /// The row-name column, with a header (often empty).
    pub fn label(name: &str) -> Column {
        Column {
            name: name.into(),
            unit: None,
            kind: ColumnKind::Label,
        }
    }

    /// A column of numbers in the table's unit.
    pub fn number(name: &str) -> Column {
        Column {
            name: name.into(),
            unit: None,
            kind: ColumnKind::Number,
        }
    }

    /// A column of numbers in `unit`.
    pub fn number_in(name: &str, unit: &str) -> Column {
        Column {
            unit: Some(unit.into()),
            ..Column::number(name)
        }
    }

    /// A column of sentences.
    pub fn prose(name: &str) -> Column {
        Column {
            name: name.into(),
            unit: None,
            kind: ColumnKind::Prose,
        }
    }

    /// The header text: the name, and the unit in parentheses.
    pub fn header(&self) -> String {
        match &self.unit {
            Some(u) => format!("{} ({u})", self.name),
            None => self.name.clone(),
        }
    }
}

/// Where a row's values come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RowSource {
    /// Computed from this dataset.
    Computed,
    /// Published in the thesis (shown under the simulated row for the thesis presets).
    Published,
}

/// A cell's verdict, where the cell says whether a check passed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// Not a verdict.
    None,
    /// The check passed.
    Pass,
    /// The check failed.
    Fail,
}

/// One cell, its text already formatted.
#[derive(Debug, Clone, PartialEq)]
pub struct Cell {
    /// The text.
    pub text: String,
    /// Whether the text is a check's verdict.
    pub verdict: Verdict,
}

impl From<String> for Cell {
    fn from(text: String) -> Cell {
        Cell {
            text: without_negative_zero(&text),
            verdict: Verdict::None,
        }
    }
}

/// The text with every word that reads as a signed zero (`-0.000`, `-0.00e0`) unsigned:
/// a value that rounds to zero has no sign worth printing.
pub fn without_negative_zero(text: &str) -> String {
    let is_negative_zero = |w: &str| {
        w.strip_prefix('-').is_some_and(|digits| {
            let mantissa = digits.split(['e', 'E']).next().unwrap_or("");
            !mantissa.is_empty()
                && mantissa.chars().all(|c| c == '0' || c == '.')
                && mantissa.starts_with('0')
        })
    };
    text.split(' ')
        .map(|w| {
            // Punctuation after a number (`-0.000,`) is not part of it.
            let number = w.trim_end_matches([',', ';', ')', ':']);
            if is_negative_zero(number) { &w[1..] } else { w }
        })
        .collect::<Vec<_>>()
        .join(" ")
}

impl From<&str> for Cell {
    fn from(text: &str) -> Cell {
        Cell::from(text.to_string())
    }
}

/// One row: a cell per column.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// Where the values come from.
    pub source: RowSource,
    /// The cells, one per column.
    pub cells: Vec<Cell>,
}

impl Row {
    /// A computed row from its cells.
    pub fn computed(cells: impl IntoIterator<Item = impl Into<Cell>>) -> Row {
        Row {
            source: RowSource::Computed,
            cells: cells.into_iter().map(Into::into).collect(),
        }
    }

    /// A published (thesis) row from its cells.
    pub fn published(cells: impl IntoIterator<Item = impl Into<Cell>>) -> Row {
        Row {
            source: RowSource::Published,
            ..Row::computed(cells)
        }
    }
}

/// A table: a title, sentences before it, columns, rows, and sentences after it.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    /// A short stable name (`noise`, `validation`, ...): the HTML table's class, for the
    /// style sheet and for tools that read the page.
    pub name: &'static str,
    /// Title (a third-level heading).
    pub title: String,
    /// Sentences shown between the title and the table.
    pub intro: Vec<String>,
    /// The columns.
    pub columns: Vec<Column>,
    /// The rows.
    pub rows: Vec<Row>,
    /// Remarks shown under the table.
    pub notes: Vec<String>,
}

impl Table {
    /// An empty table with a name, a title and columns.
    pub fn new(name: &'static str, title: impl Into<String>, columns: Vec<Column>) -> Table {
        Table {
            name,
            title: title.into(),
            intro: Vec::new(),
            columns,
            rows: Vec::new(),
            notes: Vec::new(),
        }
    }
}

/// A section of the report (a second-level heading): remarks, then its tables.
#[derive(Debug, Clone, PartialEq)]
pub struct Section {
    /// Title.
    pub title: String,
    /// Remarks shown as a list under the title.
    pub notes: Vec<String>,
    /// The tables.
    pub tables: Vec<Table>,
}

/// The sections as Markdown: `##` sections, `###` tables, GitHub pipe tables with the
/// number columns right-aligned.
pub fn to_markdown(sections: &[Section]) -> String {
    let mut out = String::new();
    for s in sections {
        let _ = writeln!(out, "## {}\n", s.title);
        bullets(&mut out, "-", &s.notes);
        for t in &s.tables {
            let _ = writeln!(out, "### {}\n", t.title);
            for p in &t.intro {
                let _ = writeln!(out, "{p}\n");
            }
            let cells = |cells: Vec<String>| format!("| {} |", cells.join(" | "));
            let _ = writeln!(
                out,
                "{}",
                cells(t.columns.iter().map(Column::header).collect())
            );
            let rule = t.columns.iter().map(|c| match c.kind {
                ColumnKind::Number => "---:".to_string(),
                ColumnKind::Label | ColumnKind::Prose => "---".to_string(),
            });
            let _ = writeln!(out, "{}", cells(rule.collect()));
            for r in &t.rows {
                // A pipe inside a cell would end it.
                let text = r.cells.iter().map(|c| c.text.replace('|', "\\|"));
                let _ = writeln!(out, "{}", cells(text.collect()));
            }
            let _ = writeln!(out);
            bullets(&mut out, "-", &t.notes);
        }
    }
    out
}

/// The sections as HTML elements (for the body of `report.html`; the style sheet there
/// right-aligns numbers and marks published rows and verdicts).
pub fn to_html(sections: &[Section]) -> String {
    let mut out = String::new();
    for s in sections {
        let _ = writeln!(out, "<h2>{}</h2>", escape(&s.title));
        html_list(&mut out, &s.notes);
        for t in &s.tables {
            let _ = writeln!(out, "<h3>{}</h3>", escape(&t.title));
            for p in &t.intro {
                let _ = writeln!(out, "<p>{}</p>", escape(p));
            }
            let _ = write!(out, "<table class=\"{}\">\n<tr>", t.name);
            for c in &t.columns {
                let _ = write!(out, "<th{}>{}</th>", class(c.kind), escape(&c.header()));
            }
            let _ = writeln!(out, "</tr>");
            for r in &t.rows {
                let source = match r.source {
                    RowSource::Computed => "sim",
                    RowSource::Published => "thesis",
                };
                let _ = write!(out, "<tr class=\"{source}\">");
                for (c, col) in r.cells.iter().zip(&t.columns) {
                    let class = match c.verdict {
                        Verdict::Pass => " class=\"pass\"",
                        Verdict::Fail => " class=\"fail\"",
                        Verdict::None => class(col.kind),
                    };
                    if col.kind == ColumnKind::Prose && c.text.chars().count() > FOLD_CHARS {
                        // A long note folds: the table stays one line a row.
                        let head: String = c.text.chars().take(FOLD_CHARS / 2).collect();
                        let _ = write!(
                            out,
                            "<td{class}><details><summary>{} ...</summary>{}</details></td>",
                            escape(&head),
                            escape(&c.text)
                        );
                    } else {
                        let _ = write!(out, "<td{class}>{}</td>", escape(&c.text));
                    }
                }
                let _ = writeln!(out, "</tr>");
            }
            let _ = writeln!(out, "</table>");
            html_list(&mut out, &t.notes);
        }
    }
    out
}

/// Notes longer than this many characters are folded in `<details>` on the HTML page.
const FOLD_CHARS: usize = 80;

fn class(kind: ColumnKind) -> &'static str {
    match kind {
        ColumnKind::Label => " class=\"label\"",
        ColumnKind::Number => "",
        ColumnKind::Prose => " class=\"note\"",
    }
}

fn html_list(out: &mut String, items: &[String]) {
    if items.is_empty() {
        return;
    }
    let _ = writeln!(out, "<ul>");
    for n in items {
        let _ = writeln!(out, "<li>{}</li>", escape(&without_negative_zero(n)));
    }
    let _ = writeln!(out, "</ul>");
}

/// The sections as plain text for a terminal: underlined titles, columns padded to their
/// widest cell (numbers right-aligned), prose columns left out.
pub fn to_text(sections: &[Section]) -> String {
    let mut out = String::new();
    for s in sections {
        let _ = writeln!(out, "{}\n{}\n", s.title, "=".repeat(width(&s.title)));
        bullets(&mut out, "  *", &s.notes);
        for t in &s.tables {
            let _ = writeln!(out, "{}\n{}\n", t.title, "-".repeat(width(&t.title)));
            for p in &t.intro {
                let _ = writeln!(out, "{p}\n");
            }
            text_grid(&mut out, t);
            let _ = writeln!(out);
            bullets(&mut out, "  *", &t.notes);
        }
    }
    out
}

/// The header and rows of a table, each column padded to its widest cell.
fn text_grid(out: &mut String, t: &Table) {
    let shown: Vec<&Column> = t
        .columns
        .iter()
        .filter(|c| c.kind != ColumnKind::Prose)
        .collect();
    let mut grid: Vec<Vec<String>> = vec![shown.iter().map(|c| c.header()).collect()];
    for r in &t.rows {
        let cells = r.cells.iter().zip(&t.columns);
        grid.push(
            cells
                .filter(|(_, c)| c.kind != ColumnKind::Prose)
                .map(|(cell, _)| cell.text.clone())
                .collect(),
        );
    }
    let widths: Vec<usize> = (0..shown.len())
        .map(|i| {
            grid.iter()
                .filter_map(|l| l.get(i))
                .map(|s| width(s))
                .max()
                .unwrap_or(0)
        })
        .collect();
    for l in &grid {
        let mut line = String::new();
        for ((text, w), c) in l.iter().zip(&widths).zip(&shown) {
            let pad = " ".repeat(w - width(text));
            if c.kind == ColumnKind::Number {
                let _ = write!(line, "  {pad}{text}");
            } else {
                let _ = write!(line, "  {text}{pad}");
            }
        }
        let _ = writeln!(out, "{}", line.trim_end());
    }
}

/// A list, one `bullet` item a line, and a blank line after it.
fn bullets(out: &mut String, bullet: &str, items: &[String]) {
    for n in items {
        let _ = writeln!(out, "{bullet} {}", without_negative_zero(n));
    }
    if !items.is_empty() {
        let _ = writeln!(out);
    }
}

/// Width on a terminal, counting characters (the tables hold no double-width ones).
fn width(s: &str) -> usize {
    s.chars().count()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Vec<Section> {
        let mut t = Table::new(
            "noise",
            "Noise",
            vec![
                Column::label(""),
                Column::number_in("sigma_x", "mg"),
                Column::prose("how"),
            ],
        );
        t.rows.push(Row::computed(["simulated", "1.250", "a | b"]));
        t.rows
            .push(Row::published(["thesis (iPhone 4)", "0.400", ""]));
        vec![Section {
            title: "Accelerometer".into(),
            notes: vec!["a note".into()],
            tables: vec![t],
        }]
    }

    /// Fails, showing `text`, unless it holds every one of `parts`.
    fn assert_has(text: &str, parts: &[&str]) {
        for p in parts {
            assert!(text.contains(p), "no {p:?} in:\n{text}");
        }
    }

    #[test]
    fn signed_zeros_lose_their_sign_and_nothing_else_does() {
        assert_eq!(without_negative_zero("-0.000"), "0.000");
        assert_eq!(without_negative_zero("-0.00 .. 1.25"), "0.00 .. 1.25");
        assert_eq!(without_negative_zero("-0.000000e0"), "0.000000e0");
        assert_eq!(without_negative_zero("-0.001 -1e-3 -"), "-0.001 -1e-3 -");
        assert_eq!(Cell::from("-0.0").text, "0.0");
        assert_eq!(
            without_negative_zero("xy -0.000, yz -0.000"),
            "xy 0.000, yz 0.000"
        );
    }

    #[test]
    fn markdown_right_aligns_numbers_and_escapes_pipes() {
        assert_has(
            &to_markdown(&sample()),
            &[
                "|  | sigma_x (mg) | how |\n| --- | ---: | --- |",
                "| simulated | 1.250 | a \\| b |",
                "- a note",
            ],
        );
    }

    #[test]
    fn html_marks_published_rows_and_label_cells() {
        assert_has(
            &to_html(&sample()),
            &["<tr class=\"thesis\"><td class=\"label\">thesis (iPhone 4)</td><td>0.400</td>"],
        );
    }

    #[test]
    fn text_pads_columns_and_leaves_prose_out() {
        let text = to_text(&sample());
        assert_has(
            &text,
            &[
                "                     sigma_x (mg)\n",
                "  simulated                 1.250\n",
            ],
        );
        assert!(!text.contains("a | b"), "{text}");
    }
}
