use super::*;
use crate::Monomial;

fn x() -> Expr {
    Expr::sym("x")
}

fn at(v: f64) -> impl Fn(&str) -> Option<f64> {
    move |n: &str| (n == "x").then_some(v)
}

fn iv(a: f64, b: f64) -> Interval {
    Interval::try_from((a, b)).unwrap()
}

#[test]
fn eval_points_and_errors() {
    // 1 - 2*x^2 / 4 + sin(x)
    let e = Expr::num(1.0) - Expr::num(2.0) * Expr::pow(x(), 2) / Expr::num(4.0)
        + Expr::call(Func::Sin, x());
    let v = e.eval(&at(3.0)).unwrap();
    assert_eq!(v, 1.0 - 2.0 * 9.0 / 4.0 + 3.0f64.sin());
    let err = Expr::sym("y").eval(&at(1.0)).unwrap_err();
    assert!(err.to_string().contains("`y`"), "{err}");
    let err = (Expr::num(1.0) / (x() - x())).eval(&at(2.0)).unwrap_err();
    assert!(matches!(err, EvalError::DivisionByZero { .. }));
    assert_eq!(
        e.symbols().into_iter().collect::<Vec<_>>(),
        vec!["x".to_string()]
    );
}

#[test]
fn interval_powers_are_tight_and_division_by_zero_is_entire() {
    let b = |n: &str| (n == "x").then(|| iv(-1.0, 1.0));
    assert_eq!(Expr::pow(x(), 2).eval_interval(&b).unwrap(), iv(0.0, 1.0));
    assert_eq!((x() * x()).eval_interval(&b).unwrap(), iv(-1.0, 1.0));
    let q = (Expr::num(1.0) / x()).eval_interval(&b).unwrap();
    assert!(q.is_entire());
    let e = Expr::call(Func::Exp, x()).eval_interval(&b).unwrap();
    assert!(e.contains(1.0f64.exp()) && e.contains((-1.0f64).exp()) && e.inf() > 0.36);
    // 0.1 is not a float: its enclosure is not a point, yet it is one ulp wide each way.
    let t = Expr::num(0.1).eval_interval(&b).unwrap();
    assert!(t.contains(0.1) && !t.is_singleton() && t.wid() < 1e-16);
    let empty = |_: &str| Some(Interval::EMPTY);
    assert!(matches!(
        x().eval_interval(&empty),
        Err(EvalError::EmptyInterval { .. })
    ));
    assert!(x().eval_interval(&|_| None).is_err());
}

#[test]
fn to_poly_and_its_errors() {
    let xv = Var::new("expr_x");
    let vars = |n: &str| (n == "x").then_some(xv);
    let params = |n: &str| (n == "k").then_some(3.0);
    // (x + k)^2 / 2 - k
    let e = Expr::pow(x() + Expr::sym("k"), 2) / Expr::num(2.0) - Expr::sym("k");
    let p = e.to_poly(&vars, &params).unwrap();
    assert_eq!(p.coeff(&Monomial::from_pairs([(xv, 2)])), 0.5);
    assert_eq!(p.coeff(&Monomial::var(xv)), 3.0);
    assert_eq!(p.coeff(&Monomial::one()), 1.5);
    let sub = e.substitute_params(&params);
    assert!(!sub.symbols().contains("k"));
    assert_eq!(sub.to_poly(&vars, &|_| None).unwrap(), p);

    let with_span = |func| Expr::Call {
        func,
        args: vec![x()],
        span: Span::new(11, 14),
    };
    let err = with_span(Func::Sin).to_poly(&vars, &params).unwrap_err();
    assert_eq!(err.to_string(), "`sin` at column 12 is not a polynomial");
    assert_eq!(err.column(), Some(12));
    let err = (Expr::num(1.0) / x()).to_poly(&vars, &params).unwrap_err();
    assert!(matches!(err, ToPolyError::DivisionByNonConstant { .. }));
    let err = (x() / (Expr::sym("k") - Expr::num(3.0)))
        .to_poly(&vars, &params)
        .unwrap_err();
    assert!(matches!(err, ToPolyError::DivisionByZero { .. }));
    let err = Expr::sym("q").to_poly(&vars, &params).unwrap_err();
    assert!(err.to_string().contains("`q`"));
    let err = Expr::pow(Expr::pow(x(), 1000), 1000)
        .to_poly(&vars, &params)
        .unwrap_err();
    assert!(matches!(
        err,
        ToPolyError::DegreeTooHigh {
            degree: 1_000_000,
            ..
        }
    ));
    let nan = |_: &str| Some(f64::NAN);
    assert!(matches!(
        Expr::sym("k").to_poly(&vars, &nan),
        Err(ToPolyError::NonFiniteParameter { .. })
    ));
    let big = Expr::num(1e300) * Expr::num(1e300);
    assert_eq!(big.to_poly(&vars, &params), Err(ToPolyError::NonFinite));
}

#[test]
fn display_uses_only_needed_parentheses() {
    let e = -Expr::pow(x(), 2) * (Expr::num(1.0) - -Expr::sym("y"));
    assert_eq!(e.to_string(), "-x^2*(1.0 - (-y))");
    let e = Expr::pow(-x(), 3);
    assert_eq!(e.to_string(), "(-x)^3");
    let e = x() - (Expr::num(-2.5) + Expr::call(Func::Cos, x()));
    assert_eq!(e.to_string(), "x - (-2.5 + cos(x))");
    let e = x() / (Expr::num(1e-7) * Expr::pow(Expr::pow(x(), 2), 3));
    assert_eq!(e.to_string(), "x/(1e-7*(x^2)^3)");
}

#[test]
fn expansions_are_bounded_before_they_are_computed() {
    let e = crate::parse_expr("(a+b+c+d+e+f+g+h)^200").expect("parses");
    let start = std::time::Instant::now();
    let err = e
        .to_poly(&|n| Some(crate::Var::new(n)), &|_| None)
        .unwrap_err();
    assert!(matches!(err, ToPolyError::TooManyTerms { .. }), "{err}");
    assert!(start.elapsed().as_secs_f64() < 1.0);
    let e = crate::parse_expr("(a+b+c+d+e)^20").expect("parses");
    assert_eq!(
        e.to_poly(&|n| Some(crate::Var::new(n)), &|_| None)
            .expect("fits")
            .len(),
        10626
    );
}
