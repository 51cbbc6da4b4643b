//! The import graph between the source files of one crate, and its circles.
//!
//! A file imports another when it names an item defined there: in a `use` declaration
//! (re-exports included) or in a path in its code (`crate::a::B`, `super::c`, or a
//! child module's name). Names are resolved to the file that *defines* them, following
//! `pub use` re-exports, so a facade that only re-exports (lib.rs, most mod.rs files)
//! adds no edge back to the files it re-exports from. `mod` declarations are not imports.
//! Inline modules (`mod tests { .. }`) belong to their file.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use syn::visit::Visit;

/// One source file and its syntax tree.
struct FileModule {
    file: PathBuf,
    ast: syn::File,
}

/// What a module path names inside its file.
#[derive(Default, Debug)]
struct ModuleTable {
    /// Items defined in the module (functions, types, consts, ...), by name.
    items: BTreeSet<String>,
    /// Inline child modules.
    inline: BTreeSet<String>,
    /// Child modules with their own file.
    file_children: BTreeSet<String>,
    /// `pub use` re-exports: name → absolute path it points to.
    reexports: BTreeMap<String, Vec<String>>,
    /// `pub use path::*` globs: the absolute module paths.
    globs: Vec<Vec<String>>,
    /// The file the module lives in.
    file: usize,
}

/// The crate's modules, keyed by absolute module path.
struct Crate {
    files: Vec<FileModule>,
    modules: BTreeMap<Vec<String>, ModuleTable>,
}

/// Error reading or parsing a crate.
#[derive(Debug)]
pub struct GraphError(pub String);

impl std::fmt::Display for GraphError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

fn parse(path: &Path) -> Result<syn::File, GraphError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| GraphError(format!("{}: {e}", path.display())))?;
    syn::parse_file(&text).map_err(|e| GraphError(format!("{}: {e}", path.display())))
}

/// The file of child module `name` declared in `parent_file` (`#[path]` is not used here).
fn child_file(parent_file: &Path, parent_is_root: bool, name: &str) -> Option<PathBuf> {
    let dir = if parent_is_root
        || parent_file
            .file_name()
            .is_some_and(|n| n == "mod.rs" || n == "lib.rs" || n == "main.rs")
    {
        parent_file.parent()?.to_path_buf()
    } else {
        parent_file.with_extension("")
    };
    [
        dir.join(format!("{name}.rs")),
        dir.join(name).join("mod.rs"),
    ]
    .into_iter()
    .find(|p| p.is_file())
}

/// Flattens a use tree into (path, name bound, is glob).
fn flatten_use(tree: &syn::UseTree, prefix: &mut Vec<String>, out: &mut Vec<(Vec<String>, bool)>) {
    match tree {
        syn::UseTree::Path(p) => {
            prefix.push(p.ident.to_string());
            flatten_use(&p.tree, prefix, out);
            prefix.pop();
        }
        syn::UseTree::Name(n) => {
            let mut path = prefix.clone();
            if n.ident != "self" {
                path.push(n.ident.to_string());
            }
            out.push((path, false));
        }
        syn::UseTree::Rename(r) => {
            let mut path = prefix.clone();
            path.push(r.ident.to_string());
            out.push((path, false));
        }
        syn::UseTree::Glob(_) => out.push((prefix.clone(), true)),
        syn::UseTree::Group(g) => {
            for t in &g.items {
                flatten_use(t, prefix, out);
            }
        }
    }
}

/// The name a use tree leaf binds (`a::b` → `b`, `a::b as c` → `c`, `a::{self}` → `a`).
fn bound_names(tree: &syn::UseTree, last: Option<&str>, out: &mut Vec<String>) {
    match tree {
        syn::UseTree::Path(p) => bound_names(&p.tree, Some(&p.ident.to_string()), out),
        syn::UseTree::Name(n) if n.ident == "self" => out.extend(last.map(str::to_string)),
        syn::UseTree::Name(n) => out.push(n.ident.to_string()),
        syn::UseTree::Rename(r) => out.push(r.rename.to_string()),
        syn::UseTree::Glob(_) => {}
        syn::UseTree::Group(g) => {
            for t in &g.items {
                bound_names(t, last, out);
            }
        }
    }
}

/// Makes a path absolute from module `at` (`crate`, `self`, `super` prefixes; a first
/// segment naming a child module of `at`). `None` for paths outside the crate.
fn absolute(path: &[String], at: &[String], children: &BTreeSet<String>) -> Option<Vec<String>> {
    let first = path.first()?;
    match first.as_str() {
        "crate" => Some(path[1..].to_vec()),
        "self" => Some(at.iter().chain(&path[1..]).cloned().collect()),
        "super" => {
            let mut base = at.to_vec();
            let mut rest = path;
            while rest.first().is_some_and(|s| s == "super") {
                base.pop()?;
                rest = &rest[1..];
            }
            Some(base.into_iter().chain(rest.iter().cloned()).collect())
        }
        name if children.contains(name) => Some(at.iter().chain(path).cloned().collect()),
        _ => None,
    }
}

impl Crate {
    fn load(root_file: &Path) -> Result<Crate, GraphError> {
        let mut c = Crate {
            files: Vec::new(),
            modules: BTreeMap::new(),
        };
        c.load_file(root_file, Vec::new(), true)?;
        Ok(c)
    }

    fn load_file(
        &mut self,
        file: &Path,
        module: Vec<String>,
        root: bool,
    ) -> Result<(), GraphError> {
        let ast = parse(file)?;
        let index = self.files.len();
        self.files.push(FileModule {
            file: file.to_path_buf(),
            ast: ast.clone(),
        });
        let mut pending = Vec::new();
        self.table_items(&ast.items, &module, index, file, root, &mut pending);
        for (name, path) in pending {
            let mut child = module.clone();
            child.push(name);
            self.load_file(&path, child, false)?;
        }
        Ok(())
    }

    /// Fills the module table of `module` from its items; inline modules recurse, file
    /// modules are returned in `pending`.
    fn table_items(
        &mut self,
        items: &[syn::Item],
        module: &[String],
        file_index: usize,
        file: &Path,
        root: bool,
        pending: &mut Vec<(String, PathBuf)>,
    ) {
        let mut table = ModuleTable {
            file: file_index,
            ..ModuleTable::default()
        };
        let mut inline = Vec::new();
        for item in items {
            let ident = match item {
                syn::Item::Const(i) => Some(i.ident.to_string()),
                syn::Item::Enum(i) => Some(i.ident.to_string()),
                syn::Item::Fn(i) => Some(i.sig.ident.to_string()),
                syn::Item::Macro(i) => i.ident.as_ref().map(|i| i.to_string()),
                syn::Item::Static(i) => Some(i.ident.to_string()),
                syn::Item::Struct(i) => Some(i.ident.to_string()),
                syn::Item::Trait(i) => Some(i.ident.to_string()),
                syn::Item::TraitAlias(i) => Some(i.ident.to_string()),
                syn::Item::Type(i) => Some(i.ident.to_string()),
                syn::Item::Union(i) => Some(i.ident.to_string()),
                _ => None,
            };
            if let Some(name) = ident {
                table.items.insert(name);
            }
            match item {
                syn::Item::Mod(m) => {
                    let name = m.ident.to_string();
                    if let Some((_, content)) = &m.content {
                        table.inline.insert(name.clone());
                        inline.push((name, content.clone()));
                    } else if let Some(path) = child_file(file, root, &name) {
                        table.file_children.insert(name.clone());
                        pending.push((name, path));
                    }
                }
                syn::Item::Use(u) if !matches!(u.vis, syn::Visibility::Inherited) => {
                    let children: BTreeSet<String> = items
                        .iter()
                        .filter_map(|i| match i {
                            syn::Item::Mod(m) => Some(m.ident.to_string()),
                            _ => None,
                        })
                        .collect();
                    let mut flat = Vec::new();
                    flatten_use(&u.tree, &mut Vec::new(), &mut flat);
                    let mut names = Vec::new();
                    bound_names(&u.tree, None, &mut names);
                    let mut names = names.into_iter();
                    for (path, glob) in flat {
                        let Some(abs) = absolute(&path, module, &children) else {
                            if !glob {
                                names.next();
                            }
                            continue;
                        };
                        if glob {
                            table.globs.push(abs);
                        } else if let Some(name) = names.next() {
                            table.reexports.insert(name, abs);
                        }
                    }
                }
                _ => {}
            }
        }
        self.modules.insert(module.to_vec(), table);
        for (name, content) in inline {
            let mut child = module.to_vec();
            child.push(name);
            self.table_items(&content, &child, file_index, file, false, pending);
        }
    }

    /// The file that defines what the absolute `path` names, following re-exports.
    fn resolve(&self, path: &[String], depth: usize) -> Option<usize> {
        if depth > 16 {
            return None;
        }
        // The longest prefix that is a module.
        let mut k = path.len();
        while k > 0 && !self.modules.contains_key(&path[..k]) {
            k -= 1;
        }
        let table = self.modules.get(&path[..k])?;
        let Some(next) = path.get(k) else {
            return Some(table.file);
        };
        if table.items.contains(next) {
            return Some(table.file);
        }
        if let Some(target) = table.reexports.get(next) {
            let mut full = target.clone();
            full.extend(path[k + 1..].iter().cloned());
            return self.resolve(&full, depth + 1);
        }
        for glob in &table.globs {
            let mut full = glob.clone();
            full.extend(path[k..].iter().cloned());
            if let Some(f) = self.resolve(&full, depth + 1) {
                return Some(f);
            }
        }
        // Enum variants, associated items, or names the table does not know (macros
        // from `macro_rules!`): the module's own file.
        Some(table.file)
    }
}

/// Collects the paths a file names, with the module each is named in.
struct PathCollector<'a> {
    krate: &'a Crate,
    module: Vec<String>,
    out: Vec<Vec<String>>,
}

impl PathCollector<'_> {
    fn push(&mut self, path: Vec<String>) {
        let children: BTreeSet<String> = self
            .krate
            .modules
            .get(&self.module)
            .map(|t| t.inline.union(&t.file_children).cloned().collect())
            .unwrap_or_default();
        if let Some(abs) = absolute(&path, &self.module, &children) {
            self.out.push(abs);
        }
    }
}

impl<'ast> Visit<'ast> for PathCollector<'_> {
    fn visit_item_use(&mut self, u: &'ast syn::ItemUse) {
        let mut flat = Vec::new();
        flatten_use(&u.tree, &mut Vec::new(), &mut flat);
        for (path, _) in flat {
            self.push(path);
        }
    }

    fn visit_path(&mut self, p: &'ast syn::Path) {
        let segs: Vec<String> = p.segments.iter().map(|s| s.ident.to_string()).collect();
        if segs.len() > 1 {
            self.push(segs);
        }
        syn::visit::visit_path(self, p);
    }

    fn visit_item_mod(&mut self, m: &'ast syn::ItemMod) {
        if let Some((_, items)) = &m.content {
            self.module.push(m.ident.to_string());
            for item in items {
                self.visit_item(item);
            }
            self.module.pop();
        }
    }
}

/// The import edges between the source files of the crate whose root is `root_file`
/// (lib.rs or main.rs), as (importer, imported) file paths relative to `base`.
pub fn file_edges(root_file: &Path, base: &Path) -> Result<BTreeSet<(String, String)>, GraphError> {
    let krate = Crate::load(root_file)?;
    let module_of: BTreeMap<usize, Vec<String>> = krate
        .modules
        .iter()
        // The file's own module: the shortest module path living in that file.
        .fold(BTreeMap::new(), |mut acc, (path, t)| {
            acc.entry(t.file)
                .and_modify(|p: &mut Vec<String>| {
                    if path.len() < p.len() {
                        *p = path.clone();
                    }
                })
                .or_insert_with(|| path.clone());
            acc
        });
    let rel = |i: usize| {
        let f = &krate.files[i].file;
        f.strip_prefix(base).unwrap_or(f).display().to_string()
    };
    let mut edges = BTreeSet::new();
    for (i, fm) in krate.files.iter().enumerate() {
        let mut collector = PathCollector {
            krate: &krate,
            module: module_of.get(&i).cloned().unwrap_or_default(),
            out: Vec::new(),
        };
        collector.visit_file(&fm.ast);
        for path in collector.out {
            if let Some(j) = krate.resolve(&path, 0)
                && j != i
            {
                edges.insert((rel(i), rel(j)));
            }
        }
    }
    Ok(edges)
}

/// The circles of an edge set: each strongly connected group of two or more files,
/// sorted.
pub fn circles(edges: &BTreeSet<(String, String)>) -> Vec<Vec<String>> {
    let nodes: BTreeSet<&String> = edges.iter().flat_map(|(a, b)| [a, b]).collect();
    let reach = |from: &String| -> BTreeSet<String> {
        let mut seen = BTreeSet::new();
        let mut stack = vec![from.clone()];
        while let Some(n) = stack.pop() {
            for (a, b) in edges {
                if *a == n && seen.insert(b.clone()) {
                    stack.push(b.clone());
                }
            }
        }
        seen
    };
    let reaches: BTreeMap<&String, BTreeSet<String>> =
        nodes.iter().map(|n| (*n, reach(n))).collect();
    let mut groups: BTreeSet<Vec<String>> = BTreeSet::new();
    for n in &nodes {
        let mut group: Vec<String> = nodes
            .iter()
            .filter(|m| {
                *m == n || (reaches[*n].contains(m.as_str()) && reaches[*m].contains(n.as_str()))
            })
            .map(|m| (*m).clone())
            .collect();
        if group.len() > 1 {
            group.sort();
            groups.insert(group);
        }
    }
    groups.into_iter().collect()
}
