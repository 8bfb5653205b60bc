//! Expression strings: parsed with `smallgain_poly::parse_expr`, every symbol checked against
//! the roles its place allows, and — for controllers and inequalities — the polynomial degree
//! bounded by `MAX_DEGREE`. Errors point at the offending character inside the string.

use super::symbols::{Role, Symbols};
use super::toml::{Src, Val};
use super::R;
use smallgain_poly::{parse_expr, Expr, MulOp, MAX_DEGREE};
use std::collections::BTreeMap;

/// Every symbol occurrence with its byte offset, left to right.
fn symbols_with_spans(e: &Expr, out: &mut Vec<(String, usize)>) {
    match e {
        Expr::Num(_) => {}
        Expr::Sym { name, span } => out.push((name.clone(), span.start)),
        Expr::Neg(e) => symbols_with_spans(e, out),
        Expr::Sum { first, rest } => {
            symbols_with_spans(first, out);
            rest.iter().for_each(|(_, t)| symbols_with_spans(t, out));
        }
        Expr::Product { first, rest } => {
            symbols_with_spans(first, out);
            rest.iter().for_each(|(_, f, _)| symbols_with_spans(f, out));
        }
        Expr::Pow { base, .. } => symbols_with_spans(base, out),
        Expr::Call { args, .. } => args.iter().for_each(|a| symbols_with_spans(a, out)),
    }
}

/// An upper bound on the polynomial degree of `e` in the symbols `is_var` accepts, or why `e`
/// is not a polynomial: `(byte offset, reason)`.
fn poly_degree(
    e: &Expr,
    is_var: &dyn Fn(&str) -> bool,
    params: &BTreeMap<String, f64>,
) -> Result<u64, (usize, String)> {
    Ok(match e {
        Expr::Num(_) => 0,
        Expr::Sym { name, .. } => u64::from(is_var(name)),
        Expr::Neg(e) => poly_degree(e, is_var, params)?,
        Expr::Sum { first, rest } => {
            let mut d = poly_degree(first, is_var, params)?;
            for (_, t) in rest {
                d = d.max(poly_degree(t, is_var, params)?);
            }
            d
        }
        Expr::Product { first, rest } => {
            let mut d = poly_degree(first, is_var, params)?;
            for (op, f, span) in rest {
                let df = poly_degree(f, is_var, params)?;
                match op {
                    MulOp::Mul => d = d.saturating_add(df),
                    MulOp::Div if df > 0 => {
                        return Err((
                            span.start,
                            "division by an expression that depends on a variable".to_string(),
                        ))
                    }
                    MulOp::Div => {
                        let value = f.eval(&|n| params.get(n).copied());
                        if value == Ok(0.0) {
                            return Err((span.start, "division by zero".to_string()));
                        }
                    }
                }
            }
            d
        }
        Expr::Pow { base, exp, .. } => {
            poly_degree(base, is_var, params)?.saturating_mul(u64::from(*exp))
        }
        Expr::Call { func, args, span } => {
            // A call of constants (`sqrt(2)`) is a constant; a call of a variable is not a
            // polynomial.
            for a in args {
                if poly_degree(a, is_var, params)? > 0 {
                    return Err((span.start, format!("`{func}` is not a polynomial")));
                }
            }
            0
        }
    })
}

/// What an expression is, and which symbols it may use.
pub(super) struct ExprRules<'s> {
    pub(super) what: &'s str,
    pub(super) allowed: &'s [Role],
    /// `Some(variables)`: the expression must be a polynomial in these.
    pub(super) polynomial_in: Option<&'s [Role]>,
}

pub(super) struct Checked {
    pub(super) expr: Expr,
    pub(super) text: String,
    pub(super) degree: Option<u64>,
}

/// Reads and checks one expression string. A wrong expression is recorded (see
/// `Src::defer`) and replaced by the placeholder `0`, so that the rest of the file is still
/// read and every bad expression is reported; only a value that is not a string stops reading.
pub(super) fn expression(
    src: &Src,
    v: &Val,
    syms: &Symbols,
    params: &BTreeMap<String, f64>,
    rules: &ExprRules,
) -> R<Checked> {
    let text = v.str(
        src,
        &format!("{} as a string such as \"2*x + 1\"", rules.what),
    )?;
    match checked_expression(src, v, syms, params, rules) {
        Ok(c) => Ok(c),
        Err(e) => {
            src.defer(e);
            Ok(Checked {
                expr: Expr::Num(0.0),
                text: text.to_string(),
                degree: Some(0),
            })
        }
    }
}

fn checked_expression(
    src: &Src,
    v: &Val,
    syms: &Symbols,
    params: &BTreeMap<String, f64>,
    rules: &ExprRules,
) -> R<Checked> {
    let text = v.str(
        src,
        &format!("{} as a string such as \"2*x + 1\"", rules.what),
    )?;
    let expr = parse_expr(text).map_err(|e| {
        let b = text
            .char_indices()
            .nth(e.column.saturating_sub(1))
            .map_or(text.len(), |(b, _)| b);
        v.err_in_string(
            src,
            text,
            b,
            &format!(
                "cannot parse {}: expected {}, found {}",
                rules.what, e.expected, e.found
            ),
        )
    })?;
    let mut occurrences = Vec::new();
    symbols_with_spans(&expr, &mut occurrences);
    for (name, at) in &occurrences {
        match syms.role(name) {
            None => {
                return Err(v.err_in_string(
                    src,
                    text,
                    *at,
                    &format!(
                        "undeclared symbol `{name}` in {}; it may use {}",
                        rules.what,
                        syms.describe(rules.allowed)
                    ),
                ))
            }
            Some(role) if !rules.allowed.contains(&role) => {
                let roles: Vec<&str> = rules.allowed.iter().map(|r| r.plural()).collect();
                return Err(v.err_in_string(
                    src,
                    text,
                    *at,
                    &format!(
                        "`{name}` is {}, but {} may use only {}",
                        role.name(),
                        rules.what,
                        roles.join(" and ")
                    ),
                ));
            }
            Some(_) => {}
        }
    }
    let degree = match rules.polynomial_in {
        None => None,
        Some(vars) => {
            let is_var = |n: &str| syms.role(n).is_some_and(|r| vars.contains(&r));
            let d = poly_degree(&expr, &is_var, params).map_err(|(at, why)| {
                v.err_in_string(
                    src,
                    text,
                    at,
                    &format!("{why}; {} must be a polynomial", rules.what),
                )
            })?;
            if d > u64::from(MAX_DEGREE) {
                return Err(v.msg(
                    src,
                    format!(
                        "{} has degree {d}, above the maximum {MAX_DEGREE}",
                        rules.what
                    ),
                ));
            }
            Some(d)
        }
    };
    Ok(Checked {
        expr,
        text: text.to_string(),
        degree,
    })
}
