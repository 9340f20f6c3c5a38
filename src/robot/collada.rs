//! COLLADA (`.dae`) meshes: the triangles of every `<geometry>` placed by the
//! visual scene's node transforms, in metres.
//!
//! Read: `<float_array>` positions through `<vertices>` and accessor stride;
//! `<triangles>`, `<polylist>`, `<polygons>`, `<trifans>` and `<tristrips>`
//! (polygons fanned); nodes with `<matrix>`, `<translate>`, `<rotate>`,
//! `<scale>`, `<instance_geometry>` and `<instance_node>`; `<unit meter>`.
//! `<up_axis>` is ignored, as ROS tools do (RViz, MoveIt's geometric_shapes):
//! a URDF's mesh is taken in its link frame as written. Lines and points are
//! skipped; anything malformed is an error naming the element.

use nalgebra::{Matrix4, Point3, Rotation3, Unit, Vector3};
use quick_xml::events::Event;
use std::collections::HashMap;

/// One XML element, namespace prefixes dropped.
#[derive(Default)]
struct Element {
    name: String,
    attributes: Vec<(String, String)>,
    text: String,
    children: Vec<Element>,
}

impl Element {
    fn attr(&self, key: &str) -> Option<&str> {
        self.attributes
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.as_str())
    }

    fn child(&self, name: &str) -> Option<&Element> {
        self.children.iter().find(|c| c.name == name)
    }

    fn all<'a>(&'a self, name: &'a str) -> impl Iterator<Item = &'a Element> + 'a {
        self.children.iter().filter(move |c| c.name == name)
    }

    /// Every descendant (depth first) named `name`.
    fn descendants<'a>(&'a self, name: &str, out: &mut Vec<&'a Element>) {
        for c in &self.children {
            if c.name == name {
                out.push(c);
            }
            c.descendants(name, out);
        }
    }

    fn numbers<T: std::str::FromStr>(&self) -> Result<Vec<T>, String> {
        self.text
            .split_whitespace()
            .map(|w| {
                w.parse()
                    .map_err(|_| format!("<{}>: `{w}` is not a number", self.name))
            })
            .collect()
    }
}

fn parse_xml(text: &str) -> Result<Element, String> {
    let mut reader = quick_xml::Reader::from_str(text);
    let mut stack = vec![Element::default()];
    let open = |e: &quick_xml::events::BytesStart| -> Result<Element, String> {
        let name = String::from_utf8_lossy(e.local_name().as_ref()).into_owned();
        let mut attributes = Vec::new();
        for a in e.attributes() {
            let a = a.map_err(|err| format!("<{name}>: bad attribute: {err}"))?;
            let key = String::from_utf8_lossy(a.key.local_name().as_ref()).into_owned();
            let value = a
                .unescape_value()
                .map_err(|err| format!("<{name}> {key}: {err}"))?
                .into_owned();
            attributes.push((key, value));
        }
        Ok(Element {
            name,
            attributes,
            ..Element::default()
        })
    };
    loop {
        let at = reader.buffer_position();
        let event = reader
            .read_event()
            .map_err(|e| format!("not XML (byte {at}): {e}"))?;
        match event {
            Event::Start(e) => stack.push(open(&e)?),
            Event::Empty(e) => {
                let element = open(&e)?;
                stack.last_mut().map(|p| p.children.push(element));
            }
            Event::Text(t) => {
                let s = t.decode().map_err(|e| format!("text (byte {at}): {e}"))?;
                if let Some(top) = stack.last_mut() {
                    top.text.push_str(&s);
                    top.text.push(' ');
                }
            }
            Event::End(_) => {
                let done = stack.pop().filter(|_| !stack.is_empty());
                match (done, stack.last_mut()) {
                    (Some(done), Some(parent)) => parent.children.push(done),
                    _ => return Err(format!("unbalanced closing tag at byte {at}")),
                }
            }
            Event::Eof => break,
            _ => {}
        }
    }
    match stack.pop() {
        Some(root) if stack.is_empty() => Ok(root),
        _ => Err("the document ends inside an element".to_string()),
    }
}

/// A triangle's corners.
pub type Corners = [Point3<f64>; 3];

/// Collects triangles (the mesh reader merges their vertices).
#[derive(Default)]
struct MeshBuilder(Vec<Corners>);

impl MeshBuilder {
    fn triangle(&mut self, a: Point3<f64>, b: Point3<f64>, c: Point3<f64>) {
        self.0.push([a, b, c]);
    }
}

/// The triangles of a COLLADA document, in metres.
pub fn dae_triangles(bytes: &[u8]) -> Result<Vec<Corners>, String> {
    let text = std::str::from_utf8(bytes).map_err(|_| "COLLADA file is not UTF-8".to_string())?;
    let root = parse_xml(text)?;
    let collada = root
        .child("COLLADA")
        .ok_or("not a COLLADA document (no <COLLADA> root)")?;
    let meter = match collada.child("asset").and_then(|a| a.child("unit")) {
        Some(u) => match u.attr("meter") {
            Some(m) => m
                .trim()
                .parse::<f64>()
                .ok()
                .filter(|m| m.is_finite() && *m > 0.0)
                .ok_or_else(|| format!("<unit meter=\"{m}\"> is not a positive number"))?,
            None => 1.0,
        },
        None => 1.0,
    };
    let mut geometries = Vec::new();
    collada.descendants("geometry", &mut geometries);
    let by_id: HashMap<&str, &Element> = geometries
        .iter()
        .filter_map(|g| g.attr("id").map(|id| (id, *g)))
        .collect();
    let mut nodes = Vec::new();
    collada.descendants("node", &mut nodes);
    let node_by_id: HashMap<&str, &Element> = nodes
        .iter()
        .filter_map(|n| n.attr("id").map(|id| (id, *n)))
        .collect();
    let scene = visual_scene(collada)?;
    let mut out = MeshBuilder::default();
    let scale = Matrix4::new_scaling(meter);
    match scene {
        Some(scene) => {
            let ctx = Context {
                geometries: &by_id,
                nodes: &node_by_id,
            };
            for node in scene.all("node") {
                ctx.place_node(node, &scale, 0, &mut out)?;
            }
        }
        None => {
            for g in &geometries {
                add_geometry(g, &scale, &mut out)?;
            }
        }
    }
    Ok(out.0)
}

fn visual_scene(collada: &Element) -> Result<Option<&Element>, String> {
    let scenes: Vec<&Element> = collada
        .all("library_visual_scenes")
        .flat_map(|l| l.all("visual_scene"))
        .collect();
    let wanted = collada
        .child("scene")
        .and_then(|s| s.child("instance_visual_scene"))
        .and_then(|i| i.attr("url"));
    match wanted {
        Some(url) => {
            let id = url.trim_start_matches('#');
            scenes
                .iter()
                .find(|s| s.attr("id") == Some(id))
                .copied()
                .map(Some)
                .ok_or_else(|| {
                    format!("<instance_visual_scene url=\"{url}\"> names no visual scene")
                })
        }
        None => Ok(scenes.first().copied()),
    }
}

struct Context<'a> {
    geometries: &'a HashMap<&'a str, &'a Element>,
    nodes: &'a HashMap<&'a str, &'a Element>,
}

/// Deepest node nesting followed (instance_node cycles end here).
const MAX_NODE_DEPTH: usize = 64;

impl Context<'_> {
    fn place_node(
        &self,
        node: &Element,
        parent: &Matrix4<f64>,
        depth: usize,
        out: &mut MeshBuilder,
    ) -> Result<(), String> {
        if depth > MAX_NODE_DEPTH {
            return Err(format!(
                "nodes nested deeper than {MAX_NODE_DEPTH} (a cycle?)"
            ));
        }
        let mut m = *parent;
        for t in &node.children {
            m *= match t.name.as_str() {
                "matrix" => {
                    let v: Vec<f64> = t.numbers()?;
                    if v.len() != 16 {
                        return Err(format!("<matrix> has {} numbers, not 16", v.len()));
                    }
                    Matrix4::from_row_slice(&v)
                }
                "translate" => match t.numbers::<f64>()?.as_slice() {
                    &[x, y, z] => Matrix4::new_translation(&Vector3::new(x, y, z)),
                    v => return Err(format!("<translate> has {} numbers, not 3", v.len())),
                },
                "scale" => match t.numbers::<f64>()?.as_slice() {
                    &[x, y, z] => Matrix4::new_nonuniform_scaling(&Vector3::new(x, y, z)),
                    v => return Err(format!("<scale> has {} numbers, not 3", v.len())),
                },
                "rotate" => match t.numbers::<f64>()?.as_slice() {
                    &[x, y, z, degrees] => match Unit::try_new(Vector3::new(x, y, z), 1e-12) {
                        Some(axis) => {
                            Rotation3::from_axis_angle(&axis, degrees.to_radians()).to_homogeneous()
                        }
                        None if degrees == 0.0 => Matrix4::identity(),
                        None => return Err("<rotate> has a zero axis".to_string()),
                    },
                    v => return Err(format!("<rotate> has {} numbers, not 4", v.len())),
                },
                "lookat" | "skew" => {
                    return Err(format!("node transform <{}> is not supported", t.name))
                }
                _ => continue,
            };
        }
        for child in &node.children {
            match child.name.as_str() {
                "instance_geometry" => {
                    let url = child.attr("url").unwrap_or("");
                    let g = self
                        .geometries
                        .get(url.trim_start_matches('#'))
                        .ok_or_else(|| {
                            format!("<instance_geometry url=\"{url}\"> names no geometry")
                        })?;
                    add_geometry(g, &m, out)?;
                }
                "instance_node" => {
                    let url = child.attr("url").unwrap_or("");
                    let n = self
                        .nodes
                        .get(url.trim_start_matches('#'))
                        .ok_or_else(|| format!("<instance_node url=\"{url}\"> names no node"))?;
                    self.place_node(n, &m, depth + 1, out)?;
                }
                "node" => self.place_node(child, &m, depth + 1, out)?,
                _ => {}
            }
        }
        Ok(())
    }
}

/// The triangles of one `<geometry>`'s `<mesh>`, transformed by `m`.
fn add_geometry(g: &Element, m: &Matrix4<f64>, out: &mut MeshBuilder) -> Result<(), String> {
    let id = g.attr("id").unwrap_or("?");
    let Some(mesh) = g.child("mesh") else {
        return Ok(()); // splines and other non-mesh geometry
    };
    let at = |message: String| format!("geometry `{id}`: {message}");
    let sources: HashMap<&str, &Element> = mesh
        .all("source")
        .filter_map(|s| s.attr("id").map(|i| (i, s)))
        .collect();
    let positions = |url: &str| -> Result<Vec<Point3<f64>>, String> {
        let key = url.trim_start_matches('#');
        let source = sources
            .get(key)
            .ok_or_else(|| at(format!("no <source id=\"{key}\">")))?;
        let values: Vec<f64> = source
            .child("float_array")
            .ok_or_else(|| at(format!("source `{key}` has no <float_array>")))?
            .numbers()
            .map_err(at)?;
        let accessor = source
            .child("technique_common")
            .and_then(|t| t.child("accessor"));
        let stride = accessor
            .and_then(|a| a.attr("stride"))
            .map(|s| {
                s.parse::<usize>()
                    .map_err(|_| at(format!("bad accessor stride `{s}`")))
            })
            .transpose()?
            .unwrap_or(3);
        let offset = accessor
            .and_then(|a| a.attr("offset"))
            .and_then(|s| s.parse::<usize>().ok())
            .unwrap_or(0);
        if stride < 3 {
            return Err(at(format!("position stride {stride} < 3")));
        }
        let count = values.len().saturating_sub(offset) / stride;
        Ok((0..count)
            .map(|k| {
                let i = offset + k * stride;
                let p = m * nalgebra::Vector4::new(values[i], values[i + 1], values[i + 2], 1.0);
                Point3::new(p.x, p.y, p.z)
            })
            .collect())
    };
    // <vertices id> maps to the POSITION source.
    let mut vertex_sets: HashMap<&str, Vec<Point3<f64>>> = HashMap::new();
    for v in mesh.all("vertices") {
        let id = v.attr("id").unwrap_or("");
        if let Some(input) = v
            .all("input")
            .find(|i| i.attr("semantic") == Some("POSITION"))
        {
            vertex_sets.insert(id, positions(input.attr("source").unwrap_or(""))?);
        }
    }
    for prim in &mesh.children {
        let kind = prim.name.as_str();
        if !matches!(
            kind,
            "triangles" | "polylist" | "polygons" | "trifans" | "tristrips"
        ) {
            continue;
        }
        let inputs: Vec<&Element> = prim.all("input").collect();
        let stride = inputs
            .iter()
            .filter_map(|i| i.attr("offset").and_then(|o| o.parse::<usize>().ok()))
            .max()
            .map_or(1, |m| m + 1);
        let vertex_input = inputs
            .iter()
            .find(|i| i.attr("semantic") == Some("VERTEX"))
            .ok_or_else(|| at(format!("<{kind}> has no VERTEX input")))?;
        let offset: usize = vertex_input
            .attr("offset")
            .unwrap_or("0")
            .parse()
            .map_err(|_| at(format!("<{kind}>: bad VERTEX offset")))?;
        let source = vertex_input
            .attr("source")
            .unwrap_or("")
            .trim_start_matches('#');
        let owned;
        let points = match vertex_sets.get(source) {
            Some(p) => p,
            None => {
                owned = positions(source)?;
                &owned
            }
        };
        let corners = |p: &Element| -> Result<Vec<Point3<f64>>, String> {
            let idx: Vec<usize> = p.numbers().map_err(at)?;
            if idx.len() % stride != 0 {
                return Err(at(format!(
                    "<{kind}><p> length is not a multiple of {stride}"
                )));
            }
            idx.chunks(stride)
                .map(|c| {
                    points.get(c[offset]).copied().ok_or_else(|| {
                        at(format!("<{kind}>: vertex index {} out of range", c[offset]))
                    })
                })
                .collect()
        };
        let fan = |poly: &[Point3<f64>], out: &mut MeshBuilder| {
            for k in 1..poly.len().saturating_sub(1) {
                out.triangle(poly[0], poly[k], poly[k + 1]);
            }
        };
        match kind {
            "triangles" => {
                for p in prim.all("p") {
                    for t in corners(p)?.chunks_exact(3) {
                        out.triangle(t[0], t[1], t[2]);
                    }
                }
            }
            "polylist" => {
                let counts: Vec<usize> = match prim.child("vcount") {
                    Some(v) => v.numbers().map_err(at)?,
                    None => Vec::new(),
                };
                let all = match prim.child("p") {
                    Some(p) => corners(p)?,
                    None => Vec::new(),
                };
                if counts.iter().sum::<usize>() != all.len() {
                    return Err(at("<polylist>: <vcount> does not add up to <p>".to_string()));
                }
                let mut start = 0;
                for n in counts {
                    fan(&all[start..start + n], out);
                    start += n;
                }
            }
            "polygons" | "trifans" => {
                for p in prim.all("p") {
                    fan(&corners(p)?, out);
                }
            }
            _ => {
                for p in prim.all("p") {
                    let strip = corners(p)?;
                    for k in 0..strip.len().saturating_sub(2) {
                        // Every other triangle of a strip is reversed to keep the winding.
                        if k % 2 == 0 {
                            out.triangle(strip[k], strip[k + 1], strip[k + 2]);
                        } else {
                            out.triangle(strip[k + 1], strip[k], strip[k + 2]);
                        }
                    }
                }
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A unit tetrahedron as polylist (two triangles) + triangles, in mm,
    /// placed by a node that translates by 1 m... in document units.
    const DAE: &str = r##"<?xml version="1.0"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset><unit name="millimeter" meter="0.001"/><up_axis>Y_UP</up_axis></asset>
  <library_geometries>
    <geometry id="tet" name="tet"><mesh>
      <source id="tet-pos"><float_array id="tet-pos-array" count="12">0 0 0 10 0 0 0 10 0 0 0 10</float_array>
        <technique_common><accessor source="#tet-pos-array" count="4" stride="3">
          <param name="X" type="float"/><param name="Y" type="float"/><param name="Z" type="float"/>
        </accessor></technique_common></source>
      <source id="tet-n"><float_array id="tet-n-array" count="3">0 0 1</float_array></source>
      <vertices id="tet-v"><input semantic="POSITION" source="#tet-pos"/></vertices>
      <polylist count="2"><input semantic="VERTEX" source="#tet-v" offset="0"/><input semantic="NORMAL" source="#tet-n" offset="1"/>
        <vcount>3 3</vcount><p>0 0 2 0 1 0 0 0 1 0 3 0</p></polylist>
      <triangles count="2"><input semantic="VERTEX" source="#tet-v" offset="0"/>
        <p>0 3 2 1 2 3</p></triangles>
    </mesh></geometry>
  </library_geometries>
  <library_visual_scenes><visual_scene id="s">
    <node id="n"><translate>1000 0 0</translate><rotate>0 0 1 90</rotate><instance_geometry url="#tet"/></node>
  </visual_scene></library_visual_scenes>
  <scene><instance_visual_scene url="#s"/></scene>
</COLLADA>"##;

    #[test]
    fn reads_polylist_and_triangles_with_units_and_node_transforms() {
        let t = dae_triangles(DAE.as_bytes()).unwrap();
        assert_eq!(t.len(), 4);
        // 10 mm edges: volume (0.01 m)³ / 6, outward (about any origin).
        let volume: f64 = t
            .iter()
            .map(|[a, b, c]| a.coords.dot(&b.coords.cross(&c.coords)) / 6.0)
            .sum();
        assert!((volume - 1e-6 / 6.0).abs() < 1e-15, "{volume}");
        // (10, 0, 0) mm rotated 90° about z, then moved 1 m along x.
        assert!(t
            .iter()
            .flatten()
            .any(|p| (p - Point3::new(1.0, 0.01, 0.0)).norm() < 1e-12));
    }

    #[test]
    fn errors_name_what_is_wrong() {
        let broken = DAE.replace("0 3 2 1 2 3", "0 3 2 1 2 9");
        assert!(dae_triangles(broken.as_bytes())
            .unwrap_err()
            .contains("index 9 out of range"));
        let missing = DAE.replace("url=\"#tet\"", "url=\"#nope\"");
        assert!(dae_triangles(missing.as_bytes())
            .unwrap_err()
            .contains("#nope"));
        assert!(dae_triangles(b"<a><b></a>").is_err());
        assert!(dae_triangles(b"<foo/>").unwrap_err().contains("COLLADA"));
    }
}
