//! Agents (specifications, preferences, start checks), operators, the
//! simulation block, and the uniqueness of names.

use super::*;

impl Checker<'_> {
    pub(super) fn formula_names(&mut self, f: &Formula) {
        match &f.kind {
            FormulaKind::Prop { name } => {
                if let Some((p, _)) = self.names.get(name) {
                    let target = match p {
                        Prop::Region(r) => resolution::Target::Region(r),
                        Prop::Label(l) => resolution::Target::Label(l),
                    };
                    self.resolution.refer(f.span, target);
                } else {
                    let fix = if self.may_suggest() {
                        let explicit = self.names.explicit().map(compact_str::CompactString::from);
                        let cells = self.regions.iter().map(|r| r.name);
                        closest(name, explicit.chain(cells)).map(|n| n.to_string())
                    } else {
                        None
                    };
                    self.push(
                        Diagnostic::new(
                            Code::UnknownName,
                            f.span,
                            format!("unknown region or label `{name}`"),
                        )
                        .label("not declared")
                        .did_you_mean(fix),
                    );
                }
            }
            FormulaKind::Not { f }
            | FormulaKind::Eventually { f, .. }
            | FormulaKind::Always { f, .. } => self.formula_names(f),
            FormulaKind::And { fs } | FormulaKind::Or { fs } => {
                fs.iter().for_each(|g| self.formula_names(g))
            }
            FormulaKind::Implies { lhs, rhs } | FormulaKind::Until { lhs, rhs, .. } => {
                self.formula_names(lhs);
                self.formula_names(rhs);
            }
            FormulaKind::True | FormulaKind::False | FormulaKind::Error => {}
        }
    }

    pub(super) fn spec(&mut self, f: Option<&Node<Field>>, part: Part) -> Option<Spec> {
        let Some(field) = f else {
            return Some(Spec::default());
        };
        let FieldValue::Formula(formula) = &field.node.value else {
            let name = part.as_str();
            self.wrong_kind(field, "a formula", &format!("{name}: G !red;"));
            return None;
        };
        let before = self.diags.len();
        self.formula_names(formula);
        if self.diags.len() > before {
            return None;
        }
        let names = &self.names;
        let regions = &self.regions;
        let labels = &self.labels;
        let resolve = |n: &str| names.get(n).map(|p| p.0);
        let name = |p: Prop| match p {
            Prop::Region(r) => regions.get(r.0 as usize).name.to_string(),
            Prop::Label(l) => labels[l.0 as usize].name.clone(),
        };
        let mut norm = Normaliser {
            resolve: &resolve,
            name: &name,
            source: self.source,
            diagnostics: Vec::new(),
            nested: Vec::new(),
        };
        let subs = norm.normalise(formula, part);
        let diags = std::mem::take(&mut norm.diagnostics);
        self.diags.extend(diags);
        Some(Spec {
            subformulas: subs?,
            nested: std::mem::take(&mut norm.nested),
            span: Some(formula.span),
        })
    }

    pub(super) fn agent(
        &mut self,
        b: &Block,
        name: &Ident,
        dynamics: &HashMap<String, (usize, Span)>,
        plants: &[Option<f64>],
    ) -> Option<Agent> {
        let set = self.fields(
            "`agent`",
            &b.fields,
            &[
                "dynamics",
                "start",
                "hard",
                "soft",
                "preference",
                "kappa",
                "human",
                "outside",
            ],
        );
        let what = format!("agent `{}`", name.node);
        let dyn_f = self.required(&set, "dynamics", &what, name.span, "dynamics plant;");
        let start_f = self.required(&set, "start", &what, name.span, "start r1;");
        let dyn_id = dyn_f
            .and_then(|f| self.name_field(f, "dynamics plant;"))
            .and_then(|d| match dynamics.get(&d.node) {
                Some(&(i, _)) => {
                    self.resolution
                        .refer(d.span, resolution::Target::Dynamics(i as u32));
                    Some(i)
                }
                None => {
                    let names: Vec<&str> = dynamics.keys().map(String::as_str).collect();
                    let fix = self.suggest(&d.node, names.iter().copied());
                    self.push(
                        Diagnostic::new(
                            Code::UnknownDynamics,
                            d.span,
                            format!("unknown dynamics `{}`", d.node),
                        )
                        .label("not declared")
                        .help("declare it with `dynamics NAME { A = …; B = …; u_max = …; }`")
                        .did_you_mean(fix),
                    );
                    None
                }
            });
        let start_ident = start_f.and_then(|f| self.name_field(f, "start r1;"));
        let start = start_ident.as_ref().and_then(|s| self.resolve_region(s));
        let hard = self.spec(set.get("hard"), Part::Hard);
        let soft = self.spec(set.get("soft"), Part::Soft);

        let preference = self.preference(set.get("preference"));
        let kappa_span = set.get("kappa").map(|f| f.span);
        let kappa = self
            .block_of(
                set.get("kappa"),
                "`kappa`",
                &["margin", "epsilon", "deadline"],
            )
            .and_then(|k| {
                let margin = self
                    .ranged(&k, "margin", |x| x >= 0.0, "non-negative")?
                    .unwrap_or(0.05);
                let epsilon = self
                    .ranged(&k, "epsilon", |x| x > 0.0, "positive")?
                    .unwrap_or(0.02);
                let deadline = self.ranged(
                    &k,
                    "deadline",
                    |x| x > 0.0 && x.is_finite(),
                    "positive and finite",
                )?;
                Some(Kappa {
                    margin,
                    epsilon,
                    deadline,
                    span: kappa_span,
                })
            });
        let human = self
            .block_of(set.get("human"), "`human`", &["u_max"])
            .and_then(|h| self.ranged(&h, "u_max", |x| x > 0.0, "positive"));

        let outside_allowed = match set.get("outside") {
            None => Some(false),
            Some(f) => {
                self.name_field(f, "outside = allowed;")
                    .and_then(|v| match v.node.as_str() {
                        "allowed" => Some(true),
                        "forbidden" => Some(false),
                        _ => {
                            self.wrong_kind(f, "`allowed` or `forbidden`", "outside = allowed;");
                            None
                        }
                    })
            }
        };
        let (mut hard, mut soft) = (hard?, soft?);
        let limit_at = soft.span.or(hard.span).unwrap_or(name.span);
        let count = hard.subformulas.len() + soft.subformulas.len();
        if count > MAX_SUBFORMULAS {
            self.push(
                Diagnostic::new(
                    Code::TooManySubformulas,
                    limit_at,
                    format!("agent `{}` has {count} subformulas, more than the limit of {MAX_SUBFORMULAS}", name.node),
                )
                .help("split the mission, or merge targets under one label"),
            );
            return None;
        }
        if let Some(start) = start {
            self.start_checks(
                &mut hard,
                &mut soft,
                start,
                start_ident.as_ref().map_or(name.span, |s| s.span),
            );
        }
        if !hard.nested.is_empty() || !soft.nested.is_empty() {
            let (regions, labels) = (&self.regions, &self.labels);
            let prop_name = |p: Prop| match p {
                Prop::Region(r) => regions.get(r.0 as usize).name.to_string(),
                Prop::Label(l) => labels[l.0 as usize].name.clone(),
            };
            let found = super::vacuity::findings(
                regions,
                hard.nested.iter().chain(&soft.nested),
                &prop_name,
            );
            self.diags.extend(found);
        }
        let bound = location_bound(hard.subformulas.iter().chain(&soft.subformulas));
        if bound > MAX_TAHD_LOCATIONS {
            self.push(
                Diagnostic::new(
                    Code::TooManyLocations,
                    limit_at,
                    format!(
                        "the timed automaton of agent `{}` could have more than {MAX_TAHD_LOCATIONS} locations",
                        name.node
                    ),
                )
                .label("the product of the subformulas' evaluation counts is over the limit")
                .help("make some deadlines hard, or split the mission"),
            );
            return None;
        }
        let dyn_id = dyn_id?;
        let plant_u_max = plants.get(dyn_id).copied().flatten();
        let (preference, kappa, human) = (preference?, kappa?, human?);
        Some(Agent {
            name: name.node.clone(),
            dynamics: dyn_id,
            start: start?,
            hard,
            soft,
            preference,
            kappa,
            human_u_max: human.or(plant_u_max).unwrap_or(1.0),
            outside_allowed: outside_allowed?,
            span: name.span,
        })
    }

    pub(super) fn block_of<'a>(
        &mut self,
        f: Option<&'a Node<Field>>,
        what: &str,
        known: &[&str],
    ) -> Option<Fields<'a>> {
        let Some(f) = f else {
            return Some(Fields {
                map: HashMap::new(),
            });
        };
        match &f.node.value {
            FieldValue::Block(fields) => Some(self.fields(what, fields, known)),
            _ => {
                let name = field_name(f).to_string();
                self.wrong_kind(
                    f,
                    "a block `{ … }`",
                    &format!("{name} {{ {} = …; }}", known.first().unwrap_or(&"")),
                );
                None
            }
        }
    }

    pub(super) fn preference(&mut self, f: Option<&Node<Field>>) -> Option<Preference> {
        let p = self.block_of(f, "`preference`", &["h", "step", "prior"])?;
        let prior = match p.get("prior") {
            None => Prior::Uniform,
            Some(pf) => self.prior(pf)?,
        };
        let h = self
            .ranged(&p, "h", |x| (0.0..=1.0).contains(&x), "in [0, 1]")?
            .unwrap_or(prior.mean());
        let step = self
            .ranged(
                &p,
                "step",
                |x| x > 0.0 && x <= 1.0 && 1.0 / x <= 1e6,
                "in (0, 1] with 1/step at most 10⁶",
            )?
            .unwrap_or(0.01);
        Some(Preference { h, step, prior })
    }

    pub(super) fn prior(&mut self, f: &Node<Field>) -> Option<Prior> {
        let help = "use `prior = uniform;` or `prior = beta(α, β);` with α, β > 0";
        match self.value(f).map(|v| (&v.node, v.span)) {
            Some((Value::Name(n), _)) if n == "uniform" => Some(Prior::Uniform),
            Some((Value::Call { name, args }, span)) if name.node == "beta" => {
                let nums: Vec<(f64, Span)> = args
                    .iter()
                    .filter_map(|a| match a.node {
                        Value::Number(x) => Some((x, a.span)),
                        _ => None,
                    })
                    .collect();
                if nums.len() != 2 || args.len() != 2 {
                    self.push(
                        Diagnostic::new(
                            Code::WrongValueKind,
                            span,
                            "`beta` takes two numbers, `beta(α, β)`",
                        )
                        .help(help),
                    );
                    return None;
                }
                for &(x, s) in &nums {
                    if !(x.is_finite() && x > 0.0) {
                        self.push(
                            Diagnostic::new(
                                Code::OutOfRange,
                                s,
                                format!("beta parameters must be positive, found {x}"),
                            )
                            .help(help),
                        );
                        return None;
                    }
                }
                Some(Prior::Beta(nums[0].0, nums[1].0))
            }
            Some((Value::Name(n), span))
            | Some((
                Value::Call {
                    name: Node { node: n, .. },
                    ..
                },
                span,
            )) => {
                let n = n.clone();
                self.push(
                    Diagnostic::new(Code::UnknownValue, span, format!("unknown prior `{n}`"))
                        .label("not a prior")
                        .help(help),
                );
                None
            }
            _ => {
                self.wrong_kind(f, "a prior", "prior = beta(2, 2);");
                None
            }
        }
    }

    pub(super) fn start_checks(
        &mut self,
        hard: &mut Spec,
        soft: &mut Spec,
        start: RegionId,
        at: Span,
    ) {
        let regions = &self.regions;
        let holds = |p: Prop| match p {
            Prop::Region(q) => q == start,
            Prop::Label(l) => regions
                .get(start.0 as usize)
                .labels
                .binary_search(&l)
                .is_ok(),
        };
        let sname = regions.get(start.0 as usize).name.clone();
        let mut found = Vec::new();
        for s in &hard.subformulas {
            match (at_start(s, &holds), &s.form) {
                (StartVerdict::Fine, _) => {}
                (StartVerdict::Violated, mitl::Form::Initial(_)) => found.push(
                    Diagnostic::new(Code::HardFalse, s.span, format!("hard subformula `{}` is false in the start region `{sname}`", s.text))
                        .label("never satisfied")
                        .with(at, "the agent starts here")
                        .help("change the start region, or move this subformula to `soft:`"),
                ),
                (StartVerdict::Violated, _) => found.push(
                    Diagnostic::new(
                        Code::StartViolatesHard,
                        s.span,
                        format!("start region `{sname}` violates hard subformula `{}` at time 0", s.text),
                    )
                    .label("violated at time 0")
                    .with(at, "the agent starts here")
                    .help("start the agent in a region this subformula allows"),
                ),
                (StartVerdict::DeadlineZero, _) => found.push(
                    Diagnostic::new(
                        Code::StartViolatesHard,
                        s.span,
                        format!("hard subformula `{}` has deadline 0 and the start region `{sname}` does not meet it", s.text),
                    )
                    .label("cannot be met after time 0")
                    .with(at, "the agent starts here")
                    .help("give the deadline a positive upper bound"),
                ),
            }
        }
        for n in &hard.nested {
            if crate::obligations::refuted_at_start(n, &holds) {
                found.push(
                    Diagnostic::new(
                        Code::StartViolatesHard,
                        n.span,
                        format!("start region `{sname}` violates hard subformula `{}` at time 0", n.text),
                    )
                    .label("violated at time 0")
                    .with(at, "the agent starts here")
                    .help("a condition this subformula decides at time 0 fails in the start region (SEMANTICS.md §12.3); start the agent in a region it allows"),
                );
            }
        }
        soft.nested.retain(|n| {
            if crate::obligations::refuted_at_start(n, &holds) {
                found.push(
                    Diagnostic::new(
                        Code::SoftFalse,
                        n.span,
                        format!("soft subformula `{}` is false in the start region `{sname}` and is dropped", n.text),
                    )
                    .label("never satisfied")
                    .with(at, "the agent starts here")
                    .help("a condition it decides at time 0 fails in the start region (SEMANTICS.md §12.3): it costs nothing and can never be met; remove it or wrap it in `F`"),
                );
                false
            } else {
                true
            }
        });
        soft.subformulas.retain(|s| {
            if matches!(s.form, mitl::Form::Initial(_)) && at_start(s, &holds) == StartVerdict::Violated {
                found.push(
                    Diagnostic::new(
                        Code::SoftFalse,
                        s.span,
                        format!("soft subformula `{}` is false in the start region `{sname}` and is dropped", s.text),
                    )
                    .label("never satisfied")
                    .with(at, "the agent starts here")
                    .help("it costs nothing and can never be met; remove it or wrap it in `F`"),
                );
                false
            } else {
                true
            }
        });
        self.diags.extend(found);
    }

    pub(super) fn operator(
        &mut self,
        b: &Block,
        name: &Ident,
        agents: &HashMap<String, (usize, Span)>,
    ) -> Option<Operator> {
        let agent = match agents.get(&name.node) {
            Some(&(i, _)) => {
                self.resolution
                    .refer(name.span, resolution::Target::Agent(i as u32));
                Some(i)
            }
            None => {
                let names: Vec<&str> = agents.keys().map(String::as_str).collect();
                let fix = self.suggest(&name.node, names.iter().copied());
                self.push(
                    Diagnostic::new(
                        Code::UnknownAgent,
                        name.span,
                        format!("unknown agent `{}`", name.node),
                    )
                    .label("no agent of this name")
                    .did_you_mean(fix),
                );
                None
            }
        };
        let set = self.fields("`operator`", &b.fields, &["true_h", "script"]);
        let kind = match (set.get("true_h"), set.get("script")) {
            (Some(_), None) => {
                let h = self.ranged(&set, "true_h", |x| (0.0..=1.0).contains(&x), "in [0, 1]")?;
                OperatorKind::TrueH(h.unwrap_or(0.5))
            }
            (None, Some(f)) => match self.value(f) {
                Some(Node {
                    node: Value::Str(s),
                    span,
                }) => OperatorKind::Script(s.clone(), *span),
                _ => {
                    self.wrong_kind(f, "a file name string", "script \"inputs.csv\";");
                    return None;
                }
            },
            (a, b) => {
                let mut d = Diagnostic::new(
                    Code::OperatorKind,
                    name.span,
                    format!(
                        "operator `{}` needs exactly one of `true_h` and `script`",
                        name.node
                    ),
                );
                if let (Some(a), Some(b)) = (a, b) {
                    d = d
                        .with(a.node.name.span, "a simulated preference")
                        .with(b.node.name.span, "a replayed script");
                }
                self.push(d.help("use `true_h = 0.8;` for a simulated human, or `script \"inputs.csv\";` to replay inputs"));
                return None;
            }
        };
        Some(Operator {
            agent: agent?,
            kind,
            span: name.span,
        })
    }

    pub(super) fn simulation(&mut self, b: &Block) -> Option<Simulation> {
        let set = self.fields(
            "`simulation`",
            &b.fields,
            &[
                "dt",
                "human_period",
                "horizon",
                "wait_step",
                "wait_max",
                "seed",
            ],
        );
        let d = Simulation::default();
        let pos = |this: &mut Self, n: &str, dflt: f64| {
            this.ranged(&set, n, |x| x > 0.0, "positive")
                .map(|v| v.unwrap_or(dflt))
        };
        let dt = pos(self, "dt", d.dt);
        let human_period = pos(self, "human_period", d.human_period);
        let horizon = pos(self, "horizon", d.horizon);
        let wait_step = pos(self, "wait_step", d.wait_step);
        let wait_max = pos(self, "wait_max", d.wait_max);
        let seed = match set.get("seed") {
            None => Some(d.seed),
            Some(f) => self.number(f).and_then(|(x, span)| {
                // Read as written: an f64 cannot hold every u64 (2^53 and
                // up would round).
                let written = self
                    .source
                    .get(span.start..span.end)
                    .map(|t| t.trim().replace('_', ""));
                if let Some(n) = written.as_deref().and_then(|t| t.parse::<u64>().ok()) {
                    Some(n)
                } else if x >= 0.0 && x.fract() == 0.0 && x < 9_007_199_254_740_992.0 {
                    Some(x as u64)
                } else {
                    self.push(
                        Diagnostic::new(
                            Code::NotAnInteger,
                            span,
                            format!("`seed` must be a whole number from 0, found {x}"),
                        )
                        .help("write `seed = 7;`"),
                    );
                    None
                }
            }),
        };
        Some(Simulation {
            dt: dt?,
            human_period: human_period?,
            horizon: horizon?,
            wait_step: wait_step?,
            wait_max: wait_max?,
            seed: seed?,
            shield: true,
        })
    }

    pub(super) fn once(&mut self, first: &mut Option<Span>, span: Span, what: &str) {
        match first {
            Some(f) => {
                let f = *f;
                self.push(
                    Diagnostic::new(Code::RepeatedItem, span, format!("`{what}` given twice"))
                        .label("given again")
                        .with(f, "first given here")
                        .help(format!(
                            "a mission has at most one `{what}` item; remove one"
                        )),
                );
            }
            None => *first = Some(span),
        }
    }

    pub(super) fn unique(
        &mut self,
        map: &mut HashMap<String, (usize, Span)>,
        name: &Ident,
        kind: &str,
        index: usize,
    ) -> bool {
        if let Some(&(_, first)) = map.get(&name.node) {
            self.push(
                Diagnostic::new(
                    Code::DuplicateName,
                    name.span,
                    format!("{kind} `{}` is declared twice", name.node),
                )
                .label("declared again")
                .with(first, "first declared here")
                .help(format!("{kind} names are unique; rename one")),
            );
            return false;
        }
        map.insert(name.node.clone(), (index, name.span));
        let target = match kind {
            "dynamics" => Some(resolution::Target::Dynamics(index as u32)),
            "agent" => Some(resolution::Target::Agent(index as u32)),
            _ => None,
        };
        if let Some(t) = target {
            self.resolution.declare(name.span, t);
        }
        true
    }
}
