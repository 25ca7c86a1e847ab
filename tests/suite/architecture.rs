//! The architecture, checked: arrows between the library's modules point only downward
//! (`docs/architecture.md`), and no file of the library or the command line takes part in an
//! import cycle. The imports are read from the source: `use` trees and inline `crate::` and
//! `super::` paths, an item re-exported by a module file resolved to the file defining it.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The library's top-level modules, bottom layer first. A module may use only modules of a
/// lower layer (or its own files).
const LAYERS: &[&[&str]] = &[
    &["util"],
    &["solver"],
    &["orbit"],
    &["model"],
    &["spectrum", "modal", "transition"],
    &["simulation"],
    &["floquet", "campbell"],
    &["intervals"],
    &["nonlinear"],
    &["row"],
    &["optimize", "sensitivity"],
    &["study"],
    &["variant_run"],
    &["dataset"],
    &["runner"],
    &["design_loop"],
    &["chart"],
    &["command"],
    &["report"],
    &["error"],
];

type Module = Vec<String>;

struct Tree {
    /// Module path -> source text (comments removed).
    files: BTreeMap<Module, String>,
    /// (module file, item) -> the child module the item is re-exported from.
    reexports: BTreeMap<(Module, String), Module>,
}

fn strip_comments(text: &str) -> String {
    text.lines()
        .map(|l| match l.find("//") {
            Some(i) => &l[..i],
            None => l,
        })
        .collect::<Vec<_>>()
        .join("\n")
}

fn read_tree(files: &mut BTreeMap<Module, String>, dir: &Path, prefix: &[String]) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_stem().unwrap().to_string_lossy().to_string();
        if path.is_dir() {
            let mut p = prefix.to_vec();
            p.push(name);
            read_tree(files, &path, &p);
        } else if prefix.is_empty() && name == "main" {
            // The binary's root only declares `mod cli`; `lib.rs` is the crate root here.
            continue;
        } else if path.extension().is_some_and(|e| e == "rs") {
            let mut module = prefix.to_vec();
            if !["mod", "lib", "main"].contains(&name.as_str()) {
                module.push(name);
            }
            let text = std::fs::read_to_string(&path).unwrap();
            files.insert(module, strip_comments(&text));
        }
    }
}

/// The paths of a `use` tree (`a::{b, c::d}` -> `a::b`, `a::c::d`).
fn expand(tree: &str) -> Vec<Vec<String>> {
    let tree = tree.trim();
    match tree.find('{') {
        None => {
            let tree = tree.split(" as ").next().unwrap();
            vec![tree
                .split("::")
                .map(|s| s.trim().to_string())
                .filter(|s| !s.is_empty() && s != "self")
                .collect()]
        }
        Some(open) => {
            let base: Vec<String> = tree[..open]
                .split("::")
                .map(|s| s.trim().to_string())
                .filter(|s| !s.is_empty())
                .collect();
            let inner = &tree[open + 1..tree.rfind('}').unwrap()];
            let (mut depth, mut start, mut parts) = (0, 0, Vec::new());
            for (i, c) in inner.char_indices() {
                match c {
                    '{' => depth += 1,
                    '}' => depth -= 1,
                    ',' if depth == 0 => {
                        parts.push(&inner[start..i]);
                        start = i + 1;
                    }
                    _ => {}
                }
            }
            parts.push(&inner[start..]);
            parts
                .into_iter()
                .filter(|p| !p.trim().is_empty())
                .flat_map(expand)
                .map(|p| base.iter().cloned().chain(p).collect())
                .collect()
        }
    }
}

/// Every `use` tree of a file, `pub` re-exports told apart.
fn use_trees(text: &str) -> Vec<(bool, String)> {
    let mut out = Vec::new();
    let mut rest = text;
    while let Some(i) = rest.find("use ") {
        let before = rest[..i].trim_end();
        let boundary = before.is_empty() || before.ends_with([';', '{', '}', ']']);
        let public = before.ends_with("pub") || before.ends_with(')');
        let after = &rest[i + 4..];
        let end = after.find(';').unwrap_or(after.len());
        if boundary || public {
            // `pub(crate) use` and `pub(super) use` re-export as `pub use` does, to fewer.
            out.push((public, after[..end].to_string()));
        }
        rest = &after[end.min(after.len())..];
    }
    out
}

/// Inline `crate::a::b` and `super::a` paths.
fn inline_paths(text: &str) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    for head in ["crate::", "super::"] {
        let mut rest = text;
        while let Some(i) = rest.find(head) {
            let prev = rest[..i].chars().last();
            let tail = &rest[i..];
            let end = tail
                .find(|c: char| !(c.is_alphanumeric() || c == '_' || c == ':'))
                .unwrap_or(tail.len());
            if !prev.is_some_and(|c| c.is_alphanumeric() || c == '_' || c == ':') {
                out.push(
                    tail[..end]
                        .split("::")
                        .filter(|s| !s.is_empty())
                        .map(str::to_string)
                        .collect(),
                );
            }
            rest = &tail[end.max(1)..];
        }
    }
    out
}

impl Tree {
    fn load(dir: &Path) -> Tree {
        let mut files = BTreeMap::new();
        read_tree(&mut files, dir, &[]);
        let mut reexports = BTreeMap::new();
        for (module, text) in &files {
            for (public, tree) in use_trees(text) {
                for path in expand(&tree).into_iter().filter(|p| public && p.len() >= 2) {
                    let mut child = module.clone();
                    child.push(path[0].clone());
                    if files.contains_key(&child) {
                        reexports.insert((module.clone(), path.last().unwrap().clone()), child);
                    }
                }
            }
        }
        Tree { files, reexports }
    }

    /// The file a path names: its longest module prefix, through one re-export.
    fn resolve(&self, path: &[String]) -> Option<Module> {
        (0..=path.len()).rev().find_map(|i| {
            let m: Module = path[..i].to_vec();
            self.files.contains_key(&m).then(|| {
                path.get(i)
                    .and_then(|item| self.reexports.get(&(m.clone(), item.clone())))
                    .cloned()
                    .unwrap_or(m)
            })
        })
    }

    /// Every file's imports, as edges between files.
    fn edges(
        &self,
        is_module_file: impl Fn(&Module) -> bool,
    ) -> BTreeMap<Module, BTreeSet<Module>> {
        let mut edges = BTreeMap::new();
        for (module, text) in &self.files {
            let mut targets = BTreeSet::new();
            let here = if is_module_file(module) {
                module.clone()
            } else {
                module[..module.len().saturating_sub(1)].to_vec()
            };
            let mut paths: Vec<Vec<String>> = use_trees(text)
                .into_iter()
                .filter(|(public, _)| !public)
                .flat_map(|(_, t)| expand(&t))
                .collect();
            paths.extend(inline_paths(text));
            for path in paths.into_iter().filter(|p| !p.is_empty()) {
                let absolute: Vec<String> = match path[0].as_str() {
                    "crate" => path[1..].to_vec(),
                    "super" => {
                        let mut base = if is_module_file(module) {
                            here[..here.len().saturating_sub(1)].to_vec()
                        } else {
                            here.clone()
                        };
                        let mut rest = &path[1..];
                        while rest.first().is_some_and(|s| s == "super") {
                            base.pop();
                            rest = &rest[1..];
                        }
                        base.into_iter().chain(rest.iter().cloned()).collect()
                    }
                    first => {
                        let mut child = here.clone();
                        child.push(first.to_string());
                        if !is_module_file(module) || !self.files.contains_key(&child) {
                            continue;
                        }
                        here.iter().cloned().chain(path.iter().cloned()).collect()
                    }
                };
                if let Some(target) = self.resolve(&absolute).filter(|t| t != module) {
                    targets.insert(target);
                }
            }
            edges.insert(module.clone(), targets);
        }
        edges
    }
}

/// The strongly connected components with more than one file (Tarjan).
fn cycles(edges: &BTreeMap<Module, BTreeSet<Module>>) -> Vec<Vec<String>> {
    struct State<'a> {
        edges: &'a BTreeMap<Module, BTreeSet<Module>>,
        index: BTreeMap<&'a Module, usize>,
        low: BTreeMap<&'a Module, usize>,
        stack: Vec<&'a Module>,
        out: Vec<Vec<String>>,
    }
    fn visit<'a>(s: &mut State<'a>, v: &'a Module) {
        let n = s.index.len();
        s.index.insert(v, n);
        s.low.insert(v, n);
        s.stack.push(v);
        for w in &s.edges[v] {
            if !s.index.contains_key(w) {
                visit(s, w);
                let lw = s.low[w];
                s.low.insert(v, s.low[v].min(lw));
            } else if s.stack.contains(&w) {
                let iw = s.index[w];
                s.low.insert(v, s.low[v].min(iw));
            }
        }
        if s.low[v] == s.index[v] {
            let mut comp = Vec::new();
            while let Some(w) = s.stack.pop() {
                comp.push(w.join("/"));
                if w == v {
                    break;
                }
            }
            if comp.len() > 1 {
                comp.sort();
                s.out.push(comp);
            }
        }
    }
    let mut s = State {
        edges,
        index: BTreeMap::new(),
        low: BTreeMap::new(),
        stack: Vec::new(),
        out: Vec::new(),
    };
    for v in edges.keys() {
        if !s.index.contains_key(v) {
            visit(&mut s, v);
        }
    }
    s.out
}

fn src() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("src")
}

fn library() -> (Tree, BTreeMap<Module, BTreeSet<Module>>) {
    let mut tree = Tree::load(&src());
    tree.files
        .retain(|m, _| m.first().is_none_or(|f| f != "cli"));
    let module_files: BTreeSet<Module> = module_files(&src());
    let edges = tree.edges(|m| module_files.contains(m));
    (tree, edges)
}

/// Modules that are a `mod.rs` or the crate root (their `super` is their parent's parent).
fn module_files(dir: &Path) -> BTreeSet<Module> {
    let mut out = BTreeSet::from([Vec::new()]);
    fn walk(dir: &Path, prefix: &[String], out: &mut BTreeSet<Module>) {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                let mut m = prefix.to_vec();
                m.push(p.file_name().unwrap().to_string_lossy().to_string());
                if p.join("mod.rs").exists() {
                    out.insert(m.clone());
                }
                walk(&p, &m, out);
            }
        }
    }
    walk(dir, &[], &mut out);
    out
}

#[test]
fn no_file_takes_part_in_an_import_cycle() {
    let (_, edges) = library();
    assert!(edges.len() > 50, "read only {} files", edges.len());
    let lib_cycles = cycles(&edges);
    assert!(
        lib_cycles.is_empty(),
        "import cycles in the library: {lib_cycles:?}"
    );

    let mut cli = Tree::load(&src());
    cli.files
        .retain(|m, _| m.first().is_some_and(|f| f == "cli"));
    let files = module_files(&src());
    let cli_edges = cli.edges(|m| files.contains(m));
    let cli_cycles = cycles(&cli_edges);
    assert!(
        cli_cycles.is_empty(),
        "import cycles in the command line: {cli_cycles:?}"
    );
}

#[test]
fn arrows_between_modules_point_down() {
    let layer = |top: &str| LAYERS.iter().position(|l| l.contains(&top));
    let (tree, edges) = library();
    for top in tree.files.keys().filter_map(|m| m.first()) {
        assert!(
            layer(top).is_some(),
            "module {top} is in no layer of LAYERS"
        );
    }
    let mut upward = Vec::new();
    for (from, targets) in &edges {
        let Some(a) = from.first() else { continue };
        for to in targets {
            let Some(b) = to.first() else { continue };
            if a != b && layer(b) >= layer(a) {
                upward.push(format!("{} -> {}", from.join("/"), to.join("/")));
            }
        }
    }
    assert!(
        upward.is_empty(),
        "imports that do not point down:\n{}",
        upward.join("\n")
    );
}

#[test]
fn the_reader_sees_a_known_cycle_and_a_known_arrow() {
    // The checks above are only as good as the import reader: a hand-made cycle must be found.
    let edges: BTreeMap<Module, BTreeSet<Module>> = [
        (
            vec!["a".to_string()],
            BTreeSet::from([vec!["b".to_string()]]),
        ),
        (
            vec!["b".to_string()],
            BTreeSet::from([vec!["a".to_string()]]),
        ),
        (vec!["c".to_string()], BTreeSet::new()),
    ]
    .into_iter()
    .collect();
    assert_eq!(cycles(&edges), vec![vec!["a".to_string(), "b".to_string()]]);
    let (_, edges) = library();
    let variant_run = edges
        .get(&vec!["variant_run".to_string()])
        .expect("variant_run.rs is read");
    assert!(
        variant_run.contains(&vec!["study".to_string()]),
        "variant_run uses study: {variant_run:?}"
    );
    let keys = edges
        .get(&vec!["model".to_string(), "keys".to_string()])
        .unwrap();
    assert!(
        keys.contains(&vec!["model".to_string(), "params".to_string()]),
        "{keys:?}"
    );
    assert_eq!(
        expand("a::{b, c::{d, e as f}}"),
        [vec!["a", "b"], vec!["a", "c", "d"], vec!["a", "c", "e"]]
    );
}

/// Whether a file's code (comments removed) opens, lists or writes files itself.
fn touches_files(text: &str) -> bool {
    let starts_word = |i: usize| {
        text[..i]
            .chars()
            .next_back()
            .is_none_or(|c| !(c.is_alphanumeric() || c == '_'))
    };
    ["fs::", "File::", "OpenOptions", "tempfile::"]
        .iter()
        .any(|p| text.match_indices(p).any(|(i, _)| starts_word(i)))
}

#[test]
fn only_the_dataset_layer_touches_files() {
    // The numerical core does no I/O, and the command line reaches files only through the
    // library, so every file rule (atomic writes, folder policy, identity) is kept in one
    // place. The one exception reads the CPU model a benchmark names beside its figures.
    let tree = Tree::load(&src());
    let allowed = |m: &Module| {
        m.first().is_some_and(|f| f == "dataset") || m.as_slice() == ["command", "bench"]
    };
    let offenders: Vec<String> = tree
        .files
        .iter()
        .filter(|(m, text)| !allowed(m) && touches_files(text))
        .map(|(m, _)| m.join("/"))
        .collect();
    assert!(
        offenders.is_empty(),
        "files outside src/dataset that touch the file system: {offenders:?}"
    );
    // The check reads what it should: the dataset's atomic writes do touch files.
    let atomic = &tree.files[&vec!["dataset".to_string(), "atomic".to_string()]];
    assert!(touches_files(atomic));
}

#[test]
fn the_library_face_is_what_docs_library_md_lists() {
    // About 680 functions were public (the DOP853 tableau, write_with, cos_cycles among them);
    // what no frontend, test or example calls is crate-private now (issue 40). A new public
    // function raises this count on purpose, never by accident.
    const MAX_PUBLIC_FNS: usize = 480;
    let tree = Tree::load(&src());
    let library = tree
        .files
        .iter()
        .filter(|(m, _)| m.first().is_none_or(|f| f != "cli"));
    let public: usize = library
        .clone()
        .map(|(_, text)| text.matches("pub fn ").count())
        .sum();
    assert!(
        public <= MAX_PUBLIC_FNS,
        "{public} public functions in the library, above {MAX_PUBLIC_FNS}: make what no frontend needs pub(crate), or list it in docs/library.md and raise the bound"
    );
    let text = |m: &[&str]| {
        let key: Module = m.iter().map(|s| s.to_string()).collect();
        tree.files[&key].clone()
    };
    assert!(text(&["solver"]).contains("pub(crate) mod dop853_tableau;"));
    assert!(text(&["dataset", "atomic"]).contains("pub(crate) fn write_with"));
    assert!(text(&["model", "cycles"]).contains("pub(crate) fn cos_cycles"));
    // Every function the face's table names is public (two chart functions it lists were
    // made crate-private with the rest).
    let doc = std::fs::read_to_string(src().join("../docs/library.md")).unwrap();
    let named: BTreeSet<&str> = doc
        .split('`')
        .skip(1)
        .step_by(2)
        .flat_map(|code| code.split(|c: char| !(c.is_alphanumeric() || c == '_')))
        .filter(|w| !w.is_empty())
        .collect();
    let all: String = library.map(|(_, text)| text.as_str()).collect();
    let hidden: Vec<&&str> = named
        .iter()
        .filter(|w| {
            all.contains(&format!("pub(crate) fn {w}("))
                && !all.contains(&format!("pub fn {w}("))
                && !all.contains(&format!("pub fn {w}<"))
        })
        .collect();
    assert!(
        hidden.is_empty(),
        "docs/library.md names functions that are crate-private: {hidden:?}"
    );
    // The face is at the crate root: a program needs no module path for it.
    let root = text(&[]);
    for item in [
        "Preset",
        "simulate",
        "StudyFile",
        "Dataset",
        "run_study",
        "AskTell",
    ] {
        assert!(root.contains(item), "lib.rs re-exports no {item}");
    }
    let _: fn() -> gearsweep::GearboxParams = || gearsweep::Preset::Seed.params();
}
