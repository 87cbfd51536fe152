//! The legend check shared by the report's and the command line's figure tests: a legend box is
//! a rectangle stroked in the legend colour; every data element drawn before it (polyline and line
//! segments, markers; grid and axes excluded by their colours) is tested against it. It reads the
//! SVG, not the layout code that placed the legend.

/// Grid lines and axes (not data): `plot::MESH`, as written in the SVG.
const MESH: [&str; 3] = ["#ECECEC", "#D6D6D6", "#333333"];
const LEGEND: &str = "#A1A1A1";
/// The canvas and the legend's background.
const WHITE: [&str; 2] = ["#FFFFFF", "white"];

type Rect = (f64, f64, f64, f64);

fn attr(n: &roxmltree::Node, name: &str) -> f64 {
    n.attribute(name)
        .and_then(|v| v.parse().ok())
        .unwrap_or(f64::NAN)
}

fn hits((ax, ay): (f64, f64), (bx, by): (f64, f64), (x0, y0, x1, y1): Rect) -> bool {
    // Sample the segment densely enough (every half pixel) to find any point inside.
    let steps = (((bx - ax).hypot(by - ay)) * 2.0).ceil().max(1.0) as usize;
    (0..=steps).any(|k| {
        let t = k as f64 / steps as f64;
        let (x, y) = (ax + t * (bx - ax), ay + t * (by - ay));
        x > x0 && x < x1 && y > y0 && y < y1
    })
}

/// Data elements as segments (markers as their box's diagonals), in document order.
fn data_segments(node: &roxmltree::Node) -> Vec<((f64, f64), (f64, f64))> {
    let stroke = node.attribute("stroke").unwrap_or("none");
    let fill = node.attribute("fill").unwrap_or("none");
    match node.tag_name().name() {
        "polyline" if !MESH.contains(&stroke) => {
            let pts: Vec<(f64, f64)> = node
                .attribute("points")
                .unwrap_or("")
                .split_whitespace()
                .filter_map(|p| {
                    let (x, y) = p.split_once(',')?;
                    Some((x.parse().ok()?, y.parse().ok()?))
                })
                .collect();
            pts.windows(2).map(|w| (w[0], w[1])).collect()
        }
        "line" if !MESH.contains(&stroke) => vec![(
            (attr(node, "x1"), attr(node, "y1")),
            (attr(node, "x2"), attr(node, "y2")),
        )],
        // Bars: a filled rectangle (not the white canvas, not a legend box) as its edges and
        // diagonals.
        "rect" if fill != "none" && !WHITE.contains(&fill) && stroke != LEGEND => {
            let (x, y) = (attr(node, "x"), attr(node, "y"));
            let (x1, y1) = (x + attr(node, "width"), y + attr(node, "height"));
            vec![
                ((x, y), (x1, y)),
                ((x1, y), (x1, y1)),
                ((x1, y1), (x, y1)),
                ((x, y1), (x, y)),
                ((x, y), (x1, y1)),
                ((x, y1), (x1, y)),
            ]
        }
        "circle" if fill != "none" || stroke != "none" => {
            let (cx, cy, r) = (attr(node, "cx"), attr(node, "cy"), attr(node, "r"));
            vec![
                ((cx - r, cy - r), (cx + r, cy + r)),
                ((cx - r, cy + r), (cx + r, cy - r)),
            ]
        }
        _ => Vec::new(),
    }
}

/// `(legend boxes found, overlaps as text)` of one SVG.
pub fn check(svg: &str) -> (usize, Vec<String>) {
    let doc = roxmltree::Document::parse(svg).expect("well-formed SVG");
    let mut data: Vec<((f64, f64), (f64, f64))> = Vec::new();
    let mut boxes: Vec<Rect> = Vec::new();
    let mut overlaps = Vec::new();
    let inside_a_box = |segs: &[((f64, f64), (f64, f64))], boxes: &[Rect]| {
        boxes.iter().any(|&(x0, y0, x1, y1)| {
            segs.iter().all(|&((ax, ay), (bx, by))| {
                [ax, bx].iter().all(|x| *x >= x0 && *x <= x1)
                    && [ay, by].iter().all(|y| *y >= y0 && *y <= y1)
            })
        })
    };
    for node in doc.descendants().filter(|n| n.is_element()) {
        if node.tag_name().name() == "rect" && node.attribute("stroke") == Some(LEGEND) {
            let (x, y) = (attr(&node, "x"), attr(&node, "y"));
            let r = (x, y, x + attr(&node, "width"), y + attr(&node, "height"));
            for &(a, b) in &data {
                if hits(a, b, r) {
                    overlaps.push(format!("legend at {r:?} covers the segment {a:?}–{b:?}"));
                    break;
                }
            }
            boxes.push(r);
            continue;
        }
        let segs = data_segments(&node);
        // A legend's own swatches lie inside its box and are not data.
        if !segs.is_empty() && !inside_a_box(&segs, &boxes) {
            data.extend(segs);
        }
    }
    (boxes.len(), overlaps)
}
