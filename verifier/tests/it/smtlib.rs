#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]
//! Every problem `verify` asks (the files `--smt-dir` writes) is strict
//! SMT-LIB 2.6 in QF_LRA: z3 parses it, and so does a checker written here
//! from the standard (commands, arities, sorts), independent of z3's
//! leniency (z3 accepts a unary `+` and `(and x)`; the standard does not).

use missionc_verifier::solver::{Recorder, Z3};
use missionc_verifier::{verify, Options};
use std::collections::HashMap;

#[derive(Debug, Clone, PartialEq)]
enum Sexp {
    Atom(String),
    List(Vec<Sexp>),
}

fn tokens(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    for line in text.lines() {
        let line = line.split(';').next().unwrap_or("");
        let mut cur = String::new();
        for ch in line.chars() {
            match ch {
                '(' | ')' => {
                    if !cur.is_empty() {
                        out.push(std::mem::take(&mut cur));
                    }
                    out.push(ch.to_string());
                }
                c if c.is_whitespace() => {
                    if !cur.is_empty() {
                        out.push(std::mem::take(&mut cur));
                    }
                }
                c => cur.push(c),
            }
        }
        if !cur.is_empty() {
            out.push(cur);
        }
    }
    out
}

fn parse(tokens: &[String]) -> Result<Vec<Sexp>, String> {
    let mut stack: Vec<Vec<Sexp>> = vec![Vec::new()];
    for t in tokens {
        match t.as_str() {
            "(" => stack.push(Vec::new()),
            ")" => {
                let list = stack.pop().ok_or("unbalanced )")?;
                stack
                    .last_mut()
                    .ok_or("unbalanced )")?
                    .push(Sexp::List(list));
            }
            a => stack.last_mut().unwrap().push(Sexp::Atom(a.to_string())),
        }
    }
    if stack.len() != 1 {
        return Err("unbalanced (".into());
    }
    Ok(stack.pop().unwrap())
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Sort {
    Real,
    Bool,
}

fn decimal(a: &str) -> bool {
    let (int, frac) = a.split_once('.').unwrap_or((a, "0"));
    let numeral = |s: &str| !s.is_empty() && s.chars().all(|c| c.is_ascii_digit());
    numeral(int) && numeral(frac) && (int == "0" || !int.starts_with('0'))
}

fn simple_symbol(a: &str) -> bool {
    let ok = |c: char| c.is_ascii_alphanumeric() || "~!@$%^&*_-+=<>.?/".contains(c);
    !a.is_empty() && a.chars().all(ok) && !a.starts_with(|c: char| c.is_ascii_digit())
}

fn sort_of(e: &Sexp, vars: &HashMap<String, Sort>) -> Result<Sort, String> {
    match e {
        Sexp::Atom(a) if a == "true" || a == "false" => Ok(Sort::Bool),
        Sexp::Atom(a) if decimal(a) => Ok(Sort::Real),
        Sexp::Atom(a) => vars.get(a).copied().ok_or(format!("undeclared `{a}`")),
        Sexp::List(l) => {
            let Some(Sexp::Atom(head)) = l.first() else {
                return Err(format!("no operator in {l:?}"));
            };
            let args: Vec<Sort> = l[1..]
                .iter()
                .map(|x| sort_of(x, vars))
                .collect::<Result<_, _>>()?;
            let all = |s: Sort| args.iter().all(|&a| a == s);
            let n = args.len();
            let bad = || Err(format!("`{head}` with {n} arguments {args:?}"));
            match head.as_str() {
                "-" if n >= 1 && all(Sort::Real) => Ok(Sort::Real),
                "+" | "*" if n >= 2 && all(Sort::Real) => Ok(Sort::Real),
                "<" | "<=" | ">" | ">=" if n >= 2 && all(Sort::Real) => Ok(Sort::Bool),
                "=" if n >= 2 && (all(Sort::Real) || all(Sort::Bool)) => Ok(Sort::Bool),
                "and" | "or" | "=>" | "xor" if n >= 2 && all(Sort::Bool) => Ok(Sort::Bool),
                "not" if n == 1 && all(Sort::Bool) => Ok(Sort::Bool),
                "ite" if n == 3 && args[0] == Sort::Bool && args[1] == args[2] => Ok(args[1]),
                _ => bad(),
            }
        }
    }
}

/// Checks a script against SMT-LIB 2.6 (the commands and the QF_LRA terms
/// the verifier can write).
fn strict(text: &str) -> Result<(), String> {
    let mut vars: HashMap<String, Sort> = HashMap::new();
    let mut logic = false;
    for cmd in parse(&tokens(text))? {
        let Sexp::List(l) = &cmd else {
            return Err(format!("not a command: {cmd:?}"));
        };
        let head = match l.first() {
            Some(Sexp::Atom(h)) => h.as_str(),
            _ => return Err(format!("not a command: {l:?}")),
        };
        match (head, &l[1..]) {
            ("set-logic", [Sexp::Atom(name)]) if name == "QF_LRA" && !logic => logic = true,
            ("declare-fun", [Sexp::Atom(name), Sexp::List(params), Sexp::Atom(sort)])
                if params.is_empty() && logic =>
            {
                if !simple_symbol(name) || vars.contains_key(name) {
                    return Err(format!("bad or repeated symbol `{name}`"));
                }
                let sort = match sort.as_str() {
                    "Real" => Sort::Real,
                    "Bool" => Sort::Bool,
                    s => return Err(format!("sort {s}")),
                };
                vars.insert(name.clone(), sort);
            }
            ("assert", [t]) if logic => {
                if sort_of(t, &vars)? != Sort::Bool {
                    return Err(format!("assert of a real: {t:?}"));
                }
            }
            ("check-sat" | "get-model" | "exit", []) if logic => {}
            _ => return Err(format!("not SMT-LIB 2.6 here: {l:?}")),
        }
    }
    Ok(())
}

#[test]
fn the_checker_knows_the_standard() {
    let ok = "(set-logic QF_LRA)\n(declare-fun x () Real)\n(assert (<= (+ x 1.0) (- 2.0)))\n(check-sat)\n";
    assert_eq!(strict(ok), Ok(()));
    for bad in [
        "(set-logic QF_LRA)\n(declare-fun x () Real)\n(assert (<= (+ x) 1.0))\n",
        "(set-logic QF_LRA)\n(declare-fun x () Real)\n(assert (and (<= x 1.0)))\n",
        "(set-logic QF_LRA)\n(declare-fun x () Real)\n(maximize x)\n",
        "(set-logic QF_LRA)\n(assert (<= y 1.0))\n",
        "(set-logic QF_LRA)\n(declare-fun x () Real)\n(assert (<= x 1e-3))\n",
        "(declare-fun x () Real)\n",
    ] {
        assert!(strict(bad).is_err(), "{bad}");
    }
}

#[test]
fn every_dumped_problem_is_strict_smtlib() {
    // One thread per example: the test is the suite's longest, and the
    // harness's other thread has long finished by the time it ends.
    let counts: Vec<usize> = std::thread::scope(|s| {
        let runs: Vec<_> = [
            "examples/case_study.mission",
            "examples/unsafe_margin.mission",
            "examples/tour.mission",
        ]
        .into_iter()
        .map(|path| s.spawn(move || dumped_problems_are_strict(path)))
        .collect();
        runs.into_iter().map(|r| r.join().unwrap()).collect()
    });
    let checked: usize = counts.iter().sum();
    assert!(counts.iter().all(|&c| c > 0), "{counts:?}");
    assert!(checked > 20, "{checked} problems");
}

/// Verifies the first agent of `path` (each transition, then every one),
/// and checks every problem posed: strict SMT-LIB, and z3 reads every
/// assertion. How many were checked.
fn dumped_problems_are_strict(path: &str) -> usize {
    let mut checked = 0;
    let text =
        std::fs::read_to_string(format!("{}/../{path}", env!("CARGO_MANIFEST_DIR"))).unwrap();
    let m = missionc_compiler::check(&text).mission.unwrap();
    for all in [false, true] {
        // Few samples of bounded model checking and a short time limit:
        // the problems' syntax is the point, not their answers.
        let solver = Recorder::new(Some(Z3 {
            timeout_ms: 1000,
            deadline: None,
        }));
        let opts = Options {
            agent: m.agents.first().map(|a| a.name.clone()),
            all,
            bmc_steps: Some(20),
            no_search: true,
            ..Options::default()
        };
        verify(&m, &opts, &solver);
        for p in solver.take() {
            let text = p.to_smtlib();
            if let Err(e) = strict(&text) {
                panic!("{path}: {e}\n{text}");
            }
            // z3's own parser takes it too: every assertion arrives.
            let z3 = z3::Solver::new();
            z3.from_string(text.as_str());
            let asserted = text.lines().filter(|l| l.starts_with("(assert ")).count();
            assert_eq!(z3.get_assertions().len(), asserted, "{path}\n{text}");
            checked += 1;
        }
    }
    checked
}
