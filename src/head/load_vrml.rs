//! VRML97 (`.wrl`) IndexedFaceSets, MPEG-4's own head format.
//!
//! The file is first parsed into a small generic node tree (only the node types that can lead
//! to geometry keep their fields; everything else is skipped by balanced brackets), then the
//! tree is walked with the Transform stack to build one [`Mesh`] per IndexedFaceSet.

use super::check_mesh::{Budget, UniqueNames};
use super::load_head::{HeadError, LoadedHead, Resources, TextureCache, file_stem};
use super::mesh::{Head, Material, MaterialRange, Mesh};
use glam::{Mat4, Quat, Vec2, Vec3};
use std::collections::HashMap;
use std::rc::Rc;

/// Deepest node nesting accepted while parsing; real heads use fewer than ten levels.
const MAX_PARSE_DEPTH: usize = 64;
/// Deepest Transform nesting while walking (USE can stack parsed depths).
const MAX_WALK_DEPTH: usize = 256;
/// Nodes visited while walking: USE inside USE can multiply the scene exponentially.
const MAX_VISITS: usize = 1_000_000;

/// Node types whose fields we keep; all others are skipped unread.
const KNOWN: &[&str] = &[
    "Transform",
    "Group",
    "Anchor",
    "Billboard",
    "Collision",
    "Switch",
    "LOD",
    "Inline",
    "Shape",
    "Appearance",
    "Material",
    "ImageTexture",
    "IndexedFaceSet",
    "Coordinate",
    "TextureCoordinate",
];

/// Loads VRML97 text. `source` names the file in messages and anonymous mesh names;
/// `textures` maps an ImageTexture `url` to the image's bytes.
pub fn load_vrml_str(
    text: &str,
    source: &str,
    textures: Resources,
) -> Result<LoadedHead, HeadError> {
    let tokens = tokenize(text, source)?;
    let mut parser = Parser {
        toks: &tokens,
        pos: 0,
        file: source,
        defs: HashMap::new(),
    };
    let mut roots = Vec::new();
    while parser.peek().is_some() {
        if let Some(n) = parser.statement(0)? {
            roots.push(n);
        }
    }
    let mut w = Walker {
        file: source,
        stem: file_stem(source),
        textures: TextureCache::new(source, textures),
        warnings: Vec::new(),
        meshes: Vec::new(),
        anonymous: 0,
        visits: 0,
        names: UniqueNames::default(),
        budget: Budget::default(),
    };
    for r in &roots {
        w.walk(r, Mat4::IDENTITY, None, 0)?;
    }
    LoadedHead {
        head: Head {
            source: source.to_string(),
            meshes: w.meshes,
        },
        warnings: w.warnings,
        animations: Vec::new(),
        morphs: Vec::new(),
        feature_points: None,
        declared_fapu: None,
    }
    .checked()
}

#[derive(Debug, Clone, PartialEq)]
enum Tok {
    /// Identifier, keyword or number.
    Word(String),
    Str(String),
    /// `{` or `[`.
    Open(char),
    /// `}` or `]`.
    Close(char),
}

#[derive(Debug, Clone)]
struct Token {
    tok: Tok,
    line: usize,
}

fn tokenize(text: &str, file: &str) -> Result<Vec<Token>, HeadError> {
    let mut out = Vec::new();
    let mut line = 1;
    let mut chars = text.chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            '\n' => line += 1,
            // Commas are whitespace in VRML97.
            c if c.is_whitespace() || c == ',' => {}
            '#' => {
                while chars.peek().is_some_and(|&c| c != '\n') {
                    chars.next();
                }
            }
            '"' => {
                let start = line;
                let mut s = String::new();
                loop {
                    match chars.next() {
                        None => return Err(HeadError::syntax(file, start, "unterminated string")),
                        Some('"') => break,
                        Some('\\') => match chars.next() {
                            Some(e) => s.push(e),
                            None => {
                                return Err(HeadError::syntax(file, start, "unterminated string"));
                            }
                        },
                        Some(ch) => {
                            if ch == '\n' {
                                line += 1;
                            }
                            s.push(ch);
                        }
                    }
                }
                out.push(Token {
                    tok: Tok::Str(s),
                    line: start,
                });
            }
            '{' | '[' => out.push(Token {
                tok: Tok::Open(c),
                line,
            }),
            '}' | ']' => out.push(Token {
                tok: Tok::Close(c),
                line,
            }),
            _ => {
                let mut s = String::from(c);
                while let Some(&n) = chars.peek() {
                    if n.is_whitespace() || matches!(n, ',' | '#' | '"' | '{' | '}' | '[' | ']') {
                        break;
                    }
                    s.push(n);
                    chars.next();
                }
                out.push(Token {
                    tok: Tok::Word(s),
                    line,
                });
            }
        }
    }
    Ok(out)
}

fn is_number(w: &str) -> bool {
    w.starts_with(|c: char| c.is_ascii_digit() || matches!(c, '-' | '+' | '.'))
}

#[derive(Debug)]
enum Value {
    /// SFNode; `None` for `NULL`.
    Node(Option<Rc<Node>>),
    Nodes(Vec<Rc<Node>>),
    /// Numbers, words and strings of an SF/MF field, in order.
    Items(Vec<Token>),
}

#[derive(Debug)]
struct Node {
    kind: String,
    def: Option<String>,
    line: usize,
    /// Empty for node types outside [`KNOWN`].
    fields: Vec<(String, Value)>,
}

impl Node {
    fn field(&self, name: &str) -> Option<&Value> {
        self.fields
            .iter()
            .rev()
            .find(|(n, _)| n == name)
            .map(|(_, v)| v)
    }

    fn node(&self, name: &str) -> Option<&Rc<Node>> {
        match self.field(name) {
            Some(Value::Node(n)) => n.as_ref(),
            _ => None,
        }
    }

    fn nodes(&self, name: &str) -> Vec<Rc<Node>> {
        match self.field(name) {
            Some(Value::Nodes(v)) => v.clone(),
            Some(Value::Node(Some(n))) => vec![n.clone()],
            _ => Vec::new(),
        }
    }

    fn items(&self, name: &str) -> Option<&[Token]> {
        match self.field(name) {
            Some(Value::Items(v)) => Some(v),
            Some(Value::Nodes(v)) if v.is_empty() => Some(&[]),
            _ => None,
        }
    }
}

struct Parser<'a> {
    toks: &'a [Token],
    pos: usize,
    file: &'a str,
    defs: HashMap<String, Rc<Node>>,
}

impl<'a> Parser<'a> {
    fn peek(&self) -> Option<&'a Token> {
        self.toks.get(self.pos)
    }

    fn peek_at(&self, k: usize) -> Option<&'a Token> {
        self.toks.get(self.pos + k)
    }

    fn next(&mut self) -> Option<&'a Token> {
        let t = self.toks.get(self.pos);
        self.pos += 1;
        t
    }

    fn last_line(&self) -> usize {
        self.toks.last().map_or(1, |t| t.line)
    }

    fn err(&self, line: usize, what: impl Into<String>) -> HeadError {
        HeadError::syntax(self.file, line, what)
    }

    fn word(&mut self, what: &str) -> Result<(&'a str, usize), HeadError> {
        match self.next() {
            Some(Token {
                tok: Tok::Word(w),
                line,
            }) => Ok((w, *line)),
            Some(t) => Err(self.err(t.line, format!("expected {what}, found {:?}", t.tok))),
            None => Err(self.err(
                self.last_line(),
                format!("expected {what}, found end of file"),
            )),
        }
    }

    /// A node, or a PROTO/EXTERNPROTO/ROUTE statement (skipped, giving `None`).
    fn statement(&mut self, depth: usize) -> Result<Option<Rc<Node>>, HeadError> {
        if let Some(Token {
            tok: Tok::Word(w), ..
        }) = self.peek()
        {
            match w.as_str() {
                "ROUTE" => {
                    self.pos += 4;
                    return Ok(None);
                }
                "PROTO" => {
                    self.pos += 2;
                    self.skip_value()?;
                    self.skip_value()?;
                    return Ok(None);
                }
                "EXTERNPROTO" => {
                    self.pos += 2;
                    self.skip_value()?;
                    self.skip_value()?;
                    return Ok(None);
                }
                _ => {}
            }
        }
        self.node(depth)
    }

    fn node(&mut self, depth: usize) -> Result<Option<Rc<Node>>, HeadError> {
        let (w, line) = self.word("a node")?;
        if depth > MAX_PARSE_DEPTH {
            return Err(self.err(line, format!("nodes nested deeper than {MAX_PARSE_DEPTH}")));
        }
        match w {
            "NULL" => Ok(None),
            "USE" => {
                let (name, line) = self.word("a name after USE")?;
                match self.defs.get(name) {
                    Some(n) => Ok(Some(n.clone())),
                    None => {
                        Err(self.err(line, format!("USE {name}: no node DEF'd with that name")))
                    }
                }
            }
            "DEF" => {
                let (name, _) = self.word("a name after DEF")?;
                let (kind, line) = self.word("a node type after DEF name")?;
                let n = self.body(kind, Some(name.to_string()), line, depth)?;
                self.defs.insert(name.to_string(), n.clone());
                Ok(Some(n))
            }
            kind => Ok(Some(self.body(kind, None, line, depth)?)),
        }
    }

    fn body(
        &mut self,
        kind: &str,
        def: Option<String>,
        line: usize,
        depth: usize,
    ) -> Result<Rc<Node>, HeadError> {
        match self.next() {
            Some(Token {
                tok: Tok::Open('{'),
                ..
            }) => {}
            Some(t) => return Err(self.err(t.line, format!("expected {{ after {kind}"))),
            None => {
                return Err(self.err(line, format!("expected {{ after {kind}, found end of file")));
            }
        }
        let mut fields = Vec::new();
        if !KNOWN.contains(&kind) {
            self.pos -= 1;
            self.skip_value()?;
            return Ok(Rc::new(Node {
                kind: kind.to_string(),
                def,
                line,
                fields,
            }));
        }
        loop {
            match self.next() {
                None => return Err(self.err(line, format!("unterminated {{ of {kind}"))),
                Some(Token {
                    tok: Tok::Close('}'),
                    ..
                }) => break,
                Some(Token {
                    tok: Tok::Word(f), ..
                }) if f == "ROUTE" => self.pos += 3,
                Some(Token {
                    tok: Tok::Word(f),
                    line: fl,
                }) => {
                    let v = self.value(f, *fl, depth)?;
                    fields.push((f.clone(), v));
                }
                Some(t) => {
                    return Err(self.err(
                        t.line,
                        format!("expected a field name of {kind}, found {:?}", t.tok),
                    ));
                }
            }
        }
        Ok(Rc::new(Node {
            kind: kind.to_string(),
            def,
            line,
            fields,
        }))
    }

    /// True when the tokens ahead start a node rather than a plain value.
    fn node_ahead(&self) -> bool {
        match (self.peek(), self.peek_at(1)) {
            (
                Some(Token {
                    tok: Tok::Word(w), ..
                }),
                next,
            ) => {
                matches!(
                    w.as_str(),
                    "DEF" | "USE" | "NULL" | "PROTO" | "EXTERNPROTO" | "ROUTE"
                ) || matches!(
                    next,
                    Some(Token {
                        tok: Tok::Open('{'),
                        ..
                    })
                )
            }
            _ => false,
        }
    }

    fn value(&mut self, field: &str, line: usize, depth: usize) -> Result<Value, HeadError> {
        match self.peek() {
            Some(Token {
                tok: Tok::Open('['),
                line: open,
            }) => {
                let open = *open;
                self.pos += 1;
                if self.node_ahead() {
                    let mut nodes = Vec::new();
                    loop {
                        match self.peek() {
                            None => {
                                return Err(self.err(open, format!("unterminated [ of {field}")));
                            }
                            Some(Token {
                                tok: Tok::Close(']'),
                                ..
                            }) => {
                                self.pos += 1;
                                return Ok(Value::Nodes(nodes));
                            }
                            _ => nodes.extend(self.statement(depth + 1)?),
                        }
                    }
                }
                let mut items = Vec::new();
                loop {
                    match self.next() {
                        None => return Err(self.err(open, format!("unterminated [ of {field}"))),
                        Some(Token {
                            tok: Tok::Close(']'),
                            ..
                        }) => return Ok(Value::Items(items)),
                        Some(
                            t @ Token {
                                tok: Tok::Word(_) | Tok::Str(_),
                                ..
                            },
                        ) => items.push(t.clone()),
                        Some(t) => {
                            return Err(self.err(
                                t.line,
                                format!("{field}: expected a value or ] (list opened at line {open}), found {:?}", t.tok),
                            ));
                        }
                    }
                }
            }
            Some(Token {
                tok: Tok::Word(_), ..
            }) if self.node_ahead() => Ok(Value::Node(self.node(depth + 1)?)),
            Some(
                t @ Token {
                    tok: Tok::Word(w), ..
                },
            ) if is_number(w) => {
                let mut items = vec![t.clone()];
                self.pos += 1;
                while let Some(
                    t @ Token {
                        tok: Tok::Word(w), ..
                    },
                ) = self.peek()
                {
                    if !is_number(w) {
                        break;
                    }
                    items.push(t.clone());
                    self.pos += 1;
                }
                Ok(Value::Items(items))
            }
            Some(
                t @ Token {
                    tok: Tok::Word(_) | Tok::Str(_),
                    ..
                },
            ) => {
                self.pos += 1;
                Ok(Value::Items(vec![t.clone()]))
            }
            Some(t) => Err(self.err(
                t.line,
                format!("expected a value for {field}, found {:?}", t.tok),
            )),
            None => Err(self.err(
                line,
                format!("expected a value for {field}, found end of file"),
            )),
        }
    }

    /// Skips one token, or one balanced `{...}`/`[...]` group, without recursion.
    fn skip_value(&mut self) -> Result<(), HeadError> {
        let mut stack: Vec<(char, usize)> = Vec::new();
        loop {
            let Some(t) = self.next() else {
                return match stack.last() {
                    Some((c, l)) => Err(self.err(*l, format!("unterminated {c}"))),
                    None => Err(self.err(self.last_line(), "unexpected end of file")),
                };
            };
            match t.tok {
                Tok::Open(c) => stack.push((c, t.line)),
                Tok::Close(c) => match stack.pop() {
                    Some((o, _)) if (o == '{') == (c == '}') => {}
                    Some((o, l)) => {
                        return Err(
                            self.err(t.line, format!("{c} closes the {o} opened at line {l}"))
                        );
                    }
                    None => return Err(self.err(t.line, format!("unexpected {c}"))),
                },
                _ => {}
            }
            if stack.is_empty() {
                return Ok(());
            }
        }
    }
}

struct Walker<'a> {
    file: &'a str,
    stem: String,
    textures: TextureCache<'a>,
    warnings: Vec<String>,
    meshes: Vec<Mesh>,
    /// Anonymous geometries so far, for `<stem>_<k>` names.
    anonymous: usize,
    visits: usize,
    names: UniqueNames,
    budget: Budget,
}

impl Walker<'_> {
    fn err(&self, line: usize, what: impl Into<String>) -> HeadError {
        HeadError::syntax(self.file, line, what)
    }

    /// `n` numbers of field `name` (none when absent).
    fn floats(&self, node: &Node, name: &str, n: usize) -> Result<Option<Vec<f32>>, HeadError> {
        let Some(items) = node.items(name) else {
            return Ok(None);
        };
        if items.len() != n {
            return Err(self.err(
                items.first().map_or(node.line, |t| t.line),
                format!(
                    "{} {name}: expected {n} numbers, found {}",
                    node.kind,
                    items.len()
                ),
            ));
        }
        items
            .iter()
            .map(|t| self.float(t, name))
            .collect::<Result<Vec<_>, _>>()
            .map(Some)
    }

    fn float(&self, t: &Token, name: &str) -> Result<f32, HeadError> {
        match &t.tok {
            Tok::Word(w) => match w.parse::<f32>() {
                Ok(v) if v.is_finite() => Ok(v),
                Ok(_) => Err(self.err(t.line, format!("{name}: {w} is not a finite number"))),
                Err(_) => Err(self.err(t.line, format!("{name}: expected a number, found {w:?}"))),
            },
            other => Err(self.err(
                t.line,
                format!("{name}: expected a number, found {other:?}"),
            )),
        }
    }

    fn int(&self, t: &Token, name: &str) -> Result<i64, HeadError> {
        let parsed = match &t.tok {
            Tok::Word(w) => match w.strip_prefix("0x").or_else(|| w.strip_prefix("0X")) {
                Some(hex) => i64::from_str_radix(hex, 16).ok(),
                None => w.parse::<i64>().ok(),
            },
            _ => None,
        };
        parsed.ok_or_else(|| {
            self.err(
                t.line,
                format!("{name}: expected an integer, found {:?}", t.tok),
            )
        })
    }

    fn transform(&self, node: &Node) -> Result<Mat4, HeadError> {
        let v3 = |f: &str, d: Vec3| -> Result<Vec3, HeadError> {
            Ok(self
                .floats(node, f, 3)?
                .map_or(d, |v| Vec3::new(v[0], v[1], v[2])))
        };
        let rot = |f: &str| -> Result<Quat, HeadError> {
            Ok(match self.floats(node, f, 4)? {
                Some(v) => {
                    let axis = Vec3::new(v[0], v[1], v[2]);
                    // A zero axis means no rotation rather than NaNs.
                    if axis.length_squared() > 0.0 {
                        Quat::from_axis_angle(axis.normalize(), v[3])
                    } else {
                        Quat::IDENTITY
                    }
                }
                None => Quat::IDENTITY,
            })
        };
        let (t, c, s) = (
            v3("translation", Vec3::ZERO)?,
            v3("center", Vec3::ZERO)?,
            v3("scale", Vec3::ONE)?,
        );
        let (r, so) = (rot("rotation")?, rot("scaleOrientation")?);
        // VRML97 §6.52: T × C × R × SR × S × −SR × −C.
        Ok(Mat4::from_translation(t + c)
            * Mat4::from_quat(r * so)
            * Mat4::from_scale(s)
            * Mat4::from_quat(so.inverse())
            * Mat4::from_translation(-c))
    }

    /// `name_hint` is the DEF of the nearest enclosing Transform/Group.
    fn walk(
        &mut self,
        node: &Node,
        m: Mat4,
        name_hint: Option<&str>,
        depth: usize,
    ) -> Result<(), HeadError> {
        self.visits += 1;
        if self.visits > MAX_VISITS || depth > MAX_WALK_DEPTH {
            return Err(self.err(
                node.line,
                "scene too large or too deeply nested (USE recursion?)",
            ));
        }
        let hint = node.def.as_deref().or(name_hint);
        match node.kind.as_str() {
            "Transform" => {
                let m = m * self.transform(node)?;
                for c in node.nodes("children") {
                    self.walk(&c, m, hint, depth + 1)?;
                }
            }
            "Group" | "Anchor" | "Billboard" | "Collision" => {
                for c in node.nodes("children") {
                    self.walk(&c, m, hint, depth + 1)?;
                }
            }
            "Switch" => {
                let choice = node
                    .items("whichChoice")
                    .and_then(|i| i.first())
                    .map(|t| self.int(t, "whichChoice"));
                let k = choice.transpose()?.unwrap_or(-1);
                let kids = node.nodes("choice");
                if let Some(c) = usize::try_from(k).ok().and_then(|k| kids.get(k)) {
                    self.walk(c, m, hint, depth + 1)?;
                }
            }
            "LOD" => {
                // The finest level is the one to animate.
                if let Some(c) = node.nodes("level").first() {
                    self.walk(c, m, hint, depth + 1)?;
                }
            }
            "Inline" => self
                .warnings
                .push(format!("{}:{}: Inline not followed", self.file, node.line)),
            "Shape" => self.shape(node, m, name_hint)?,
            _ => {}
        }
        Ok(())
    }

    fn shape(
        &mut self,
        shape: &Node,
        m: Mat4,
        transform_def: Option<&str>,
    ) -> Result<(), HeadError> {
        let Some(geo) = shape.node("geometry") else {
            return Ok(());
        };
        if geo.kind != "IndexedFaceSet" {
            self.warnings.push(format!(
                "{}:{}: skipped {} geometry (only IndexedFaceSet is loaded)",
                self.file, geo.line, geo.kind
            ));
            return Ok(());
        }
        let name = match geo
            .def
            .as_deref()
            .or(shape.def.as_deref())
            .or(transform_def)
        {
            Some(n) => n.to_string(),
            None => {
                self.anonymous += 1;
                format!("{}_{}", self.stem, self.anonymous - 1)
            }
        };
        // Names are how callers find meshes, so a USE'd geometry must not shadow the first.
        let unique = self.names.make(&name);
        let material = self.material(shape, &unique)?;
        let mut mesh = self.faces(geo, unique)?;
        mesh.materials = vec![material];
        mesh.material_ranges = vec![MaterialRange {
            start: 0,
            end: mesh.triangles.len() as u32,
            material: 0,
        }];
        mesh.head_from_mesh = m;
        self.budget.add(self.file, &mesh)?;
        self.meshes.push(mesh);
        Ok(())
    }

    fn material(&mut self, shape: &Node, mesh_name: &str) -> Result<Material, HeadError> {
        let mut mat = Material {
            name: mesh_name.to_string(),
            ..Material::default()
        };
        let Some(app) = shape.node("appearance") else {
            return Ok(mat);
        };
        if let Some(m) = app.node("material") {
            if let Some(d) = &m.def {
                mat.name = d.clone();
            }
            if let Some(c) = self.floats(m, "diffuseColor", 3)? {
                mat.base_color[..3].copy_from_slice(&c);
            }
            if let Some(t) = self.floats(m, "transparency", 1)? {
                mat.base_color[3] = 1.0 - t[0];
            }
        }
        if let Some(tex) = app.node("texture") {
            if tex.kind != "ImageTexture" {
                self.warnings.push(format!(
                    "{}:{}: {} not supported, no texture",
                    self.file, tex.line, tex.kind
                ));
            } else if let Some(url) = tex.items("url").and_then(|u| u.first()) {
                let (Tok::Str(u) | Tok::Word(u)) = &url.tok else {
                    unreachable!("items hold words and strings")
                };
                mat.texture = self.textures.get(u, &mut self.warnings);
            }
        }
        Ok(mat)
    }

    /// Splits an index list at -1 into polygons; a last polygon without -1 also counts.
    fn polygons(
        &self,
        items: &[Token],
        field: &str,
        limit: usize,
        mesh: &str,
        what: &str,
    ) -> Result<Vec<Vec<u32>>, HeadError> {
        let mut polys = vec![Vec::new()];
        for t in items {
            let i = self.int(t, field)?;
            if i == -1 {
                polys.push(Vec::new());
            } else if i < 0 || i as u64 >= limit as u64 {
                return Err(self.err(
                    t.line,
                    format!("{field} {i} out of range (mesh {mesh} has {limit} {what})"),
                ));
            } else {
                polys.last_mut().expect("starts non-empty").push(i as u32);
            }
        }
        if polys.last().is_some_and(Vec::is_empty) {
            polys.pop();
        }
        Ok(polys)
    }

    fn faces(&mut self, ifs: &Node, name: String) -> Result<Mesh, HeadError> {
        let points = |n: Option<&Rc<Node>>, dim: usize| -> Result<Vec<f32>, HeadError> {
            let Some(n) = n else { return Ok(Vec::new()) };
            let items = n.items("point").unwrap_or(&[]);
            if items.len() % dim != 0 {
                return Err(self.err(
                    items.last().map_or(n.line, |t| t.line),
                    format!(
                        "{} point: {} numbers is not a multiple of {dim} (mesh {name})",
                        n.kind,
                        items.len()
                    ),
                ));
            }
            items.iter().map(|t| self.float(t, "point")).collect()
        };
        let p = points(ifs.node("coord"), 3)?;
        let positions: Vec<Vec3> = p
            .chunks_exact(3)
            .map(|c| Vec3::new(c[0], c[1], c[2]))
            .collect();
        let t = points(ifs.node("texCoord"), 2)?;
        let mut uvs: Vec<Vec2> = t.chunks_exact(2).map(|c| Vec2::new(c[0], c[1])).collect();

        let polys = self.polygons(
            ifs.items("coordIndex").unwrap_or(&[]),
            "coordIndex",
            positions.len(),
            &name,
            "points",
        )?;
        let uv_polys = if ifs.node("texCoord").is_none() {
            None
        } else if let Some(ti) = ifs.items("texCoordIndex").filter(|i| !i.is_empty()) {
            Some(self.polygons(ti, "texCoordIndex", uvs.len(), &name, "texture coordinates")?)
        } else {
            // VRML97: without texCoordIndex, coordIndex indexes the texture coordinates too.
            let ci = ifs.items("coordIndex").unwrap_or(&[]);
            Some(self.polygons(
                ci,
                "coordIndex (as texCoordIndex)",
                uvs.len(),
                &name,
                "texture coordinates",
            )?)
        };
        let uv_polys = uv_polys.filter(|u| {
            let same = u.len() == polys.len() && u.iter().zip(&polys).all(|(a, b)| a.len() == b.len());
            if !same {
                self.warnings.push(format!(
                    "{}:{}: texCoordIndex polygons do not match coordIndex in mesh {name}; texture coordinates dropped",
                    self.file, ifs.line
                ));
            }
            same
        });
        if uv_polys.is_none() {
            uvs.clear();
        }
        // Counter-clockwise is the Mesh convention; flip `ccw FALSE` faces to match.
        let ccw = !matches!(ifs.items("ccw").and_then(|i| i.first()), Some(Token { tok: Tok::Word(w), .. }) if w == "FALSE");
        let fan = |poly: &[u32], out: &mut Vec<[u32; 3]>| {
            for k in 1..poly.len().saturating_sub(1) {
                out.push(if ccw {
                    [poly[0], poly[k], poly[k + 1]]
                } else {
                    [poly[0], poly[k + 1], poly[k]]
                });
            }
        };
        let (mut triangles, mut triangle_uvs) = (Vec::new(), Vec::new());
        let mut degenerate = 0;
        for (k, poly) in polys.iter().enumerate() {
            if poly.len() < 3 {
                degenerate += 1;
                continue;
            }
            fan(poly, &mut triangles);
            if let Some(u) = &uv_polys {
                fan(&u[k], &mut triangle_uvs);
            }
        }
        if degenerate > 0 {
            self.warnings.push(format!(
                "{}:{}: mesh {name}: skipped {degenerate} polygons with fewer than 3 corners",
                self.file, ifs.line
            ));
        }
        let mut mesh = Mesh::new(name, positions, triangles);
        mesh.uvs = uvs;
        mesh.triangle_uvs = triangle_uvs;
        Ok(mesh)
    }
}
