//! `report.html`: a Markdown report (`report.md` of a sweep) as one self-contained page, every
//! figure inlined as a PNG `data:` URI, every table an HTML table, nothing fetched (a
//! Content-Security-Policy forbids it). The page is converted from the Markdown file itself,
//! so it holds exactly what `report.md` holds.
//!
//! The Markdown understood is what the reports write: ATX headings, paragraphs, `- ` lists,
//! pipe tables (with `\|` in cells), `![alt](file.png)` images, `**bold**`, `*italic*`,
//! `` `code` `` and fenced code blocks.

use std::fmt::Write;
use std::path::Path;

const CSS: &str = "body{font:15px/1.5 system-ui,'DejaVu Sans',sans-serif;color:#1d2330;\
max-width:1100px;margin:2em auto;padding:0 1.5em;background:#fff}\
h1{font-size:1.6em;border-bottom:2px solid #d9dde5;padding-bottom:.2em}\
h2{font-size:1.3em;margin-top:1.8em;border-bottom:1px solid #e3e6ec}h3{font-size:1.1em}\
table{border-collapse:collapse;margin:.8em 0;font-size:13px;display:block;overflow-x:auto}\
th,td{border:1px solid #d0d5de;padding:3px 8px;text-align:right;white-space:nowrap}\
th{background:#f0f2f6}td:first-child,th:first-child{text-align:left}\
tr:nth-child(even) td{background:#f8f9fb}code{background:#f0f2f6;padding:0 3px;border-radius:3px;\
font-size:.92em}pre{background:#f0f2f6;padding:.6em;overflow-x:auto}\
figure{margin:1em 0}figure img{max-width:100%;height:auto;border:1px solid #e3e6ec}\
figcaption{font-size:13px;color:#5a6372}.missing{color:#b00020}\
.toc{background:#f6f7f9;border:1px solid #e3e6ec;padding:.5em 1em;font-size:14px}\
.toc ol{margin:.3em 0;columns:2}a{color:#1f5fbf}";

/// Nothing leaves the page; the one inline script checks that every figure decoded.
const CSP: &str =
    "default-src 'none'; img-src data:; style-src 'unsafe-inline'; script-src 'unsafe-inline'";

/// Collects the page's errors and counts the figures that decoded into `#report-probe` (read
/// by the browser test, tests/replay_browser.rs).
const PROBE_JS: &str =
    "const errs=[];addEventListener('error',e=>errs.push('error: '+(e.message||e.type)),true);\
document.addEventListener('securitypolicyviolation',e=>errs.push('blocked: '+e.blockedURI));\
addEventListener('load',()=>{const im=[...document.images];\
document.getElementById('report-probe').textContent=JSON.stringify({ready:true,errors:errs,\
images:im.length,decoded:im.filter(i=>i.complete&&i.naturalWidth>0).length,\
tables:document.querySelectorAll('table').length});});";

pub fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// Inline Markdown: code spans first (their text is literal), then bold and italic.
fn inline(text: &str) -> String {
    let mut out = String::new();
    let mut rest = text;
    while let Some(a) = rest.find('`') {
        let Some(len) = rest[a + 1..].find('`') else {
            break;
        };
        out.push_str(&emphasis(&escape(&rest[..a])));
        let _ = write!(out, "<code>{}</code>", escape(&rest[a + 1..a + 1 + len]));
        rest = &rest[a + 2 + len..];
    }
    out.push_str(&emphasis(&escape(rest)));
    out
}

/// `**x**` → bold, then `*x*` → italic (a lone `*`, as in "N·(D+2)*", stays as it is).
fn emphasis(s: &str) -> String {
    let pair = |s: &str, mark: &str, tag: &str| {
        let mut out = String::new();
        let mut rest = s;
        while let Some(a) = rest.find(mark) {
            let after = &rest[a + mark.len()..];
            match after.find(mark) {
                Some(b) if b > 0 && !after.starts_with(' ') => {
                    let _ = write!(out, "{}<{tag}>{}</{tag}>", &rest[..a], &after[..b]);
                    rest = &after[b + mark.len()..];
                }
                _ => {
                    out.push_str(&rest[..a + mark.len()]);
                    rest = after;
                }
            }
        }
        out.push_str(rest);
        out
    };
    pair(&pair(s, "**", "strong"), "*", "em")
}

/// The cells of a table row `| a | b \| c |`.
fn cells(line: &str) -> Vec<String> {
    let t = line.trim();
    let t = t.strip_prefix('|').unwrap_or(t);
    let t = t.strip_suffix('|').unwrap_or(t);
    let mut out = vec![String::new()];
    let mut chars = t.chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            '\\' if chars.peek() == Some(&'|') => {
                out.last_mut().unwrap().push('|');
                chars.next();
            }
            '|' => out.push(String::new()),
            _ => out.last_mut().unwrap().push(c),
        }
    }
    out.iter().map(|c| c.trim().to_string()).collect()
}

fn is_rule(line: &str) -> bool {
    let c = cells(line);
    !c.is_empty()
        && c.iter()
            .all(|x| !x.is_empty() && x.chars().all(|ch| matches!(ch, '-' | ':')))
}

/// `![alt](file)` alone on a line.
fn image(line: &str) -> Option<(&str, &str)> {
    let t = line.trim().strip_prefix("![")?;
    let (alt, rest) = t.split_once("](")?;
    let file = rest.strip_suffix(')')?;
    Some((alt, file))
}

/// An image of `dir` as a data: URI (PNG; None if it cannot be read or is not below `dir`).
fn data_uri(dir: &Path, file: &str) -> Option<String> {
    if file.contains("..") || file.starts_with('/') || file.contains(':') {
        return None;
    }
    let bytes = std::fs::read(dir.join(file)).ok()?;
    let mime = if file.ends_with(".png") {
        "image/png"
    } else if file.ends_with(".svg") {
        "image/svg+xml"
    } else {
        return None;
    };
    Some(format!(
        "data:{mime};base64,{}",
        super::base64::encode(&bytes)
    ))
}

/// The body of the page for Markdown `md` whose images are files of `dir`.
pub fn body(md: &str, dir: &Path) -> String {
    let lines: Vec<&str> = md.lines().collect();
    let mut html = String::new();
    let mut para: Vec<&str> = Vec::new();
    let flush = |para: &mut Vec<&str>, html: &mut String| {
        if !para.is_empty() {
            let _ = writeln!(html, "<p>{}</p>", inline(&para.join(" ")));
            para.clear();
        }
    };
    let mut sections: Vec<String> = Vec::new();
    let mut i = 0;
    while i < lines.len() {
        let line = lines[i];
        let t = line.trim();
        if t.is_empty() {
            flush(&mut para, &mut html);
            i += 1;
        } else if t.starts_with("```") {
            flush(&mut para, &mut html);
            let mut code = Vec::new();
            i += 1;
            while i < lines.len() && !lines[i].trim().starts_with("```") {
                code.push(lines[i]);
                i += 1;
            }
            let _ = writeln!(html, "<pre><code>{}</code></pre>", escape(&code.join("\n")));
            i += 1;
        } else if let Some(level) =
            (1..=6).find(|&n| t.starts_with(&"#".repeat(n)) && t[n..].starts_with(' '))
        {
            flush(&mut para, &mut html);
            let text = inline(t[level..].trim());
            if level == 2 {
                sections.push(text.clone());
                let _ = writeln!(html, "<h2 id=\"s{}\">{text}</h2>", sections.len());
            } else {
                let _ = writeln!(html, "<h{level}>{text}</h{level}>");
            }
            i += 1;
        } else if let Some((alt, file)) = image(t) {
            flush(&mut para, &mut html);
            match data_uri(dir, file) {
                Some(uri) => {
                    let _ = writeln!(
                        html,
                        "<figure><img src=\"{uri}\" alt=\"{}\"><figcaption>{}</figcaption></figure>",
                        escape(alt),
                        escape(file)
                    );
                }
                None => {
                    let _ = writeln!(
                        html,
                        "<p class=\"missing\">figure {} is missing</p>",
                        escape(file)
                    );
                }
            }
            i += 1;
        } else if t.starts_with('|') && i + 1 < lines.len() && is_rule(lines[i + 1]) {
            flush(&mut para, &mut html);
            html.push_str("<table>\n<thead><tr>");
            for c in cells(t) {
                let _ = write!(html, "<th>{}</th>", inline(&c));
            }
            html.push_str("</tr></thead>\n<tbody>\n");
            i += 2;
            while i < lines.len() && lines[i].trim().starts_with('|') {
                html.push_str("<tr>");
                for c in cells(lines[i]) {
                    let _ = write!(html, "<td>{}</td>", inline(&c));
                }
                html.push_str("</tr>\n");
                i += 1;
            }
            html.push_str("</tbody>\n</table>\n");
        } else if t.starts_with("- ") || t.starts_with("* ") {
            flush(&mut para, &mut html);
            html.push_str("<ul>\n");
            while i < lines.len() {
                let l = lines[i].trim();
                if l.starts_with("- ") || l.starts_with("* ") {
                    let _ = writeln!(html, "<li>{}</li>", inline(&l[2..]));
                } else if !l.is_empty() && lines[i].starts_with("  ") {
                    // a continuation line of the item
                    let last = html.rfind("</li>").unwrap_or(html.len());
                    html.insert_str(last, &format!(" {}", inline(l)));
                } else {
                    break;
                }
                i += 1;
            }
            html.push_str("</ul>\n");
        } else {
            para.push(t);
            i += 1;
        }
    }
    flush(&mut para, &mut html);
    // a table of contents of the sections, after the title
    if sections.len() >= 3 {
        let mut toc = String::from("<nav class=\"toc\"><strong>Contents</strong><ol>");
        for (k, s) in sections.iter().enumerate() {
            let _ = write!(toc, "<li><a href=\"#s{}\">{s}</a></li>", k + 1);
        }
        toc.push_str("</ol></nav>\n");
        let at = html.find("</h1>\n").map_or(0, |a| a + 6);
        html.insert_str(at, &toc);
    }
    html
}

/// The whole page: `title`, then [`body`].
pub fn page(title: &str, md: &str, dir: &Path) -> String {
    format!(
        "<!doctype html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <meta http-equiv=\"Content-Security-Policy\" content=\"{CSP}\">\n\
         <title>{}</title>\n<style>{CSS}</style>\n<script>{PROBE_JS}</script>\n</head>\n<body>\n{}\
         <pre id=\"report-probe\" hidden>{{}}</pre>\n</body>\n</html>\n",
        escape(title),
        body(md, dir)
    )
}

/// Writes `dir/report.html` from `dir/report.md`.
pub fn write_from_markdown(dir: &Path) -> std::io::Result<std::path::PathBuf> {
    let md = std::fs::read_to_string(dir.join("report.md"))?;
    let title = md
        .lines()
        .find_map(|l| l.strip_prefix("# "))
        .unwrap_or("report")
        .to_string();
    let path = dir.join("report.html");
    std::fs::write(&path, page(&title, &md, dir))?;
    Ok(path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tables_headings_lists_and_inline_markup() {
        let md = "# Sweep report: x\n\nDesign `lhs`, **bold** and *it*.\nsecond line\n\n\
                  | status | count |\n|---|---|\n| ok | 3 |\n| a \\| b | 1 |\n\n- one `a<b`\n- two\n";
        let h = body(md, Path::new("/nonexistent"));
        assert!(h.contains("<h1>Sweep report: x</h1>"), "{h}");
        assert!(h.contains("<p>Design <code>lhs</code>, <strong>bold</strong> and <em>it</em>. second line</p>"), "{h}");
        assert!(
            h.contains("<thead><tr><th>status</th><th>count</th></tr></thead>"),
            "{h}"
        );
        assert!(h.contains("<tr><td>ok</td><td>3</td></tr>"), "{h}");
        assert!(h.contains("<td>a | b</td>"), "{h}");
        assert!(h.contains("<li>one <code>a&lt;b</code></li>"), "{h}");
        assert_eq!(h.matches("<li>").count(), 2);
        // fewer than three sections: no table of contents
        assert!(!h.contains("toc"));
    }

    #[test]
    fn sections_get_a_table_of_contents_after_the_title() {
        let h = body(
            "# T\n\n## A\n\nx\n\n## B\n\n## C `c`\n",
            Path::new("/nonexistent"),
        );
        let toc = h.find("<nav class=\"toc\">").expect("a toc");
        assert!(
            toc > h.find("</h1>").unwrap() && toc < h.find("<h2").unwrap(),
            "{h}"
        );
        assert!(
            h.contains("<li><a href=\"#s3\">C <code>c</code></a></li>"),
            "{h}"
        );
        assert!(h.contains("<h2 id=\"s2\">B</h2>"), "{h}");
    }

    #[test]
    fn images_are_inlined_or_reported_missing() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("f.png"), [0x89, b'P', b'N', b'G']).unwrap();
        let h = body(
            "![a fig](f.png)\n\n![gone](g.png)\n\n![up](../x.png)\n",
            dir.path(),
        );
        // 89 50 4e 47 in base64
        assert!(h.contains("src=\"data:image/png;base64,iVBORw==\""), "{h}");
        assert!(h.contains("figure g.png is missing"), "{h}");
        assert!(h.contains("figure ../x.png is missing"), "{h}");
    }

    #[test]
    fn a_lone_star_is_no_emphasis() {
        assert_eq!(emphasis("N·(D+2) * 3"), "N·(D+2) * 3");
        assert_eq!(emphasis("a **b** c"), "a <strong>b</strong> c");
    }
}
