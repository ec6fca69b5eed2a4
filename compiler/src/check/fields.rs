//! The fields of a block: which are known, required, their values and
//! matrices, and the dynamics built from them.

use super::*;

impl Checker<'_> {
    pub(super) fn fields<'a>(
        &mut self,
        what: &str,
        fields: &'a [Node<Field>],
        known: &[&str],
    ) -> Fields<'a> {
        let mut map: HashMap<&'a str, &'a Node<Field>> = HashMap::new();
        for f in fields {
            if matches!(f.node.value, FieldValue::Error) {
                continue;
            }
            let name = field_name(f);
            if !known.contains(&name) {
                let fix = self.suggest(name, known.iter().copied());
                self.push(
                    Diagnostic::new(
                        Code::UnknownField,
                        f.node.name.span,
                        format!("unknown field `{name}` in {what}"),
                    )
                    .label("not a field here")
                    .help(format!("the fields of {what} are {}", list(known)))
                    .did_you_mean(fix),
                );
                continue;
            }
            if let Some(first) = map.get(name) {
                let first = first.node.name.span;
                self.push(
                    Diagnostic::new(
                        Code::RepeatedField,
                        f.node.name.span,
                        format!("field `{name}` given twice"),
                    )
                    .label("given again")
                    .with(first, "first given here")
                    .help("remove one of them"),
                );
                continue;
            }
            map.insert(name, f);
        }
        Fields { map }
    }

    pub(super) fn required<'a>(
        &mut self,
        set: &Fields<'a>,
        name: &str,
        what: &str,
        at: Span,
        example: &str,
    ) -> Option<&'a Node<Field>> {
        let f = set.get(name);
        if f.is_none() {
            self.push(
                Diagnostic::new(
                    Code::MissingField,
                    at,
                    format!("{what} has no `{name}` field"),
                )
                .label(format!("`{name}` is required"))
                .help(format!("add `{example}`")),
            );
        }
        f
    }

    pub(super) fn wrong_kind(&mut self, f: &Node<Field>, wants: &str, example: &str) {
        self.push(
            Diagnostic::new(
                Code::WrongValueKind,
                f.span,
                format!("`{}` takes {wants}", field_name(f)),
            )
            .label("not the right kind of value")
            .help(format!("write `{example}`")),
        );
    }

    pub(super) fn value<'a>(&self, f: &'a Node<Field>) -> Option<&'a Node<Value>> {
        match &f.node.value {
            FieldValue::Assign(v) | FieldValue::Bare(v) => Some(v),
            _ => None,
        }
    }

    pub(super) fn number(&mut self, f: &Node<Field>) -> Option<(f64, Span)> {
        let name = field_name(f).to_string();
        match self.value(f).map(|v| (&v.node, v.span)) {
            Some((Value::Number(x), span)) => {
                if x.is_finite() {
                    Some((*x, span))
                } else {
                    self.non_finite(&Node { node: *x, span });
                    None
                }
            }
            _ => {
                self.wrong_kind(f, "a number", &format!("{name} = 1.0;"));
                None
            }
        }
    }

    /// A number field that must satisfy `ok`; `rule` says the range.
    pub(super) fn ranged(
        &mut self,
        set: &Fields<'_>,
        name: &str,
        ok: impl Fn(f64) -> bool,
        rule: &str,
    ) -> Option<Option<f64>> {
        let Some(f) = set.get(name) else {
            return Some(None);
        };
        let (x, span) = self.number(f)?;
        if !ok(x) {
            self.push(
                Diagnostic::new(
                    Code::OutOfRange,
                    span,
                    format!("`{name}` must be {rule}, found {x}"),
                )
                .label("out of range")
                .help(format!("give `{name}` a value {rule}")),
            );
            return None;
        }
        Some(Some(x))
    }

    pub(super) fn name_field(&mut self, f: &Node<Field>, example: &str) -> Option<Ident> {
        match self.value(f) {
            Some(Node {
                node: Value::Name(n),
                span,
            }) => Some(Node {
                node: n.clone(),
                span: *span,
            }),
            _ => {
                self.wrong_kind(f, "a name", example);
                None
            }
        }
    }

    pub(super) fn matrix(&mut self, f: &Node<Field>) -> Option<(DMatrix<f64>, Span)> {
        let name = field_name(f).to_string();
        let example = format!("{name} = [[1, 0], [0, 1]];");
        let Some(Node {
            node: Value::List(rows),
            span,
        }) = self.value(f)
        else {
            self.wrong_kind(f, "a matrix (a list of rows)", &example);
            return None;
        };
        let span = *span;
        let mut data: Vec<Vec<f64>> = Vec::with_capacity(rows.len());
        for row in rows {
            let Value::List(cells) = &row.node else {
                self.wrong_kind(f, "a matrix (a list of rows)", &example);
                return None;
            };
            let mut r = Vec::with_capacity(cells.len());
            for c in cells {
                match c.node {
                    Value::Number(x) if x.is_finite() => r.push(x),
                    Value::Number(x) => {
                        self.non_finite(&Node {
                            node: x,
                            span: c.span,
                        });
                        return None;
                    }
                    _ => {
                        self.wrong_kind(f, "a matrix of numbers", &example);
                        return None;
                    }
                }
            }
            data.push(r);
        }
        let cols = data.first().map_or(0, Vec::len);
        if data.is_empty() || cols == 0 {
            self.push(
                Diagnostic::new(Code::MatrixShape, span, format!("`{name}` is empty"))
                    .help(format!("write `{example}`")),
            );
            return None;
        }
        if let Some((i, r)) = data.iter().enumerate().find(|(_, r)| r.len() != cols) {
            self.push(
                Diagnostic::new(
                    Code::MatrixShape,
                    rows[i].span,
                    format!(
                        "row {} of `{name}` has {} entries, the first row has {cols}",
                        i + 1,
                        r.len()
                    ),
                )
                .help("every row of a matrix has the same length"),
            );
            return None;
        }
        let m = DMatrix::from_fn(data.len(), cols, |i, j| data[i][j]);
        Some((m, span))
    }

    // ----- items ----------------------------------------------------------

    pub(super) fn dynamics(&mut self, b: &Block, name: &Ident) -> Option<Dynamics> {
        let set = self.fields("`dynamics`", &b.fields, &["A", "B", "u_max", "gain"]);
        let what = format!("dynamics `{}`", name.node);
        let a = self.required(&set, "A", &what, name.span, "A = [[0, 0], [0, 0]];");
        let bm = self.required(&set, "B", &what, name.span, "B = [[1, 0], [0, 1]];");
        let u = self.required(&set, "u_max", &what, name.span, "u_max = 1.0;");
        let a = a.and_then(|f| self.matrix(f));
        let bm = bm.and_then(|f| self.matrix(f));
        let u_max = match u {
            Some(_) => self.ranged(&set, "u_max", |x| x > 0.0, "positive")?,
            None => None,
        };
        let gain = self
            .ranged(&set, "gain", |x| x > 0.0, "positive")?
            .unwrap_or(1.0);
        let ((a, aspan), (bm, bspan), u_max) = (a?, bm?, u_max?);
        let n = self.dimension.map(|d| d.0);
        let mut ok = true;
        if a.nrows() != a.ncols() || n.is_some_and(|n| a.nrows() != n) {
            let want = n.unwrap_or(a.nrows());
            let mut d = Diagnostic::new(
                Code::MatrixShape,
                aspan,
                format!(
                    "`A` is {} × {}, but must be {want} × {want}",
                    a.nrows(),
                    a.ncols()
                ),
            )
            .label("wrong shape");
            if let Some((n, first)) = self.dimension {
                d = d.with(first, format!("the workspace is {n}-dimensional"));
            }
            self.push(d.help(format!(
                "`A` is n × n with n = {want}, the regions' dimension"
            )));
            ok = false;
        }
        if bm.nrows() != a.nrows() && ok {
            self.push(
                Diagnostic::new(
                    Code::MatrixShape,
                    bspan,
                    format!("`B` has {} rows, but `A` has {}", bm.nrows(), a.nrows()),
                )
                .label("wrong number of rows")
                .help("`B` is n × m: one row per state, one column per input"),
            );
            ok = false;
        }
        ok.then(|| Dynamics {
            name: name.node.clone(),
            a,
            b: bm,
            u_max,
            gain,
            span: name.span,
        })
    }
}
