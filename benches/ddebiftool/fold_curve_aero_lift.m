% The work of `maglev analyze cycle-curve aero_lift --kind fold --params t_p t_d
% --set t_d=0.036 --start-range 0.002 0.02 --range 0.033 0.036` in
% DDE-BIFTOOL, for the row of `cargo bench --bench speed` beside it:
% aero_lift (paper variant, Wu et al. 2021, eq. (8); k_p = 2000 A/m,
% k_d = 20 A s/m, C_L = 0) at t_d = 36 ms, the equilibrium's Hopf point in
% t_p, the branch of periodic orbits from it to its fold of cycles, and that
% fold continued in (t_p, t_d) down to t_d = 33 ms.
%
% Run (Octave 7.3 from Debian, a DDE-BIFTOOL checkout in DIR):
%   octave --no-gui -q --eval "ddebiftool='DIR'; run('benches/ddebiftool/fold_curve_aero_lift.m')"
% It prints the wall time (start-up excluded), the fold on the branch and the
% fold curve's last point. Derivatives are DDE-BIFTOOL's finite differences.
% Collocation: 40 intervals of degree 4.
%
% Under Octave 7.3 (Debian) with DDE-BIFTOOL's master of 2026-12-23 the
% branch and its fold are found, but SetupPOfold stops in
% dde_sys_cond_collect with `cat: dimension mismatch` (it joins the 0x1
% residual of the default user conditions with the 1xk row of the fold's),
% so the bench row has no DDE-BIFTOOL time.
addpath([ddebiftool '/ddebiftool'], [ddebiftool '/ddebiftool_extra_psol'], ...
        [ddebiftool '/ddebiftool_utilities'], [ddebiftool '/ddebiftool_extra_nmfm']);
m = 6300; mu0 = 4*pi*1e-7; delta0 = 0.01; N = 290; A = 0.622; g = 9.8; kp = 2000; kd = 20;
I0 = 2*delta0/N*sqrt(m*g/(mu0*A)); k2 = mu0*A*N^2/(4*delta0^2); k1 = 2*k2*I0;
mu11 = k1*kp; mu12 = -k1*I0/delta0; mu21 = k1*kd; mu31 = k2*kp^2; mu32 = -k2*4*I0*kp/delta0;
mu33 = k2*3*I0^2/delta0^2; mu41 = 2*k2*kp*kd; mu42 = -k2*4*I0*kd/delta0; mu51 = k2*kd^2;
% parameters [t_p, t_d]; x(:, 1, :) now, x(:, 2, :) delayed by t_p, x(:, 3, :) by t_d
rhs = @(x, p) [x(2, 1, :); ...
    -(mu11*x(1, 2, :) + mu12*x(1, 1, :) + mu21*x(2, 3, :) + mu31*x(1, 2, :).^2 + mu32*x(1, 1, :).*x(1, 2, :) ...
      + mu33*x(1, 1, :).^2 + mu41*x(1, 2, :).*x(2, 3, :) + mu42*x(1, 1, :).*x(2, 3, :) + mu51*x(2, 3, :).^2)/m];
funcs = set_funcs('sys_rhs', rhs, 'sys_tau', @() [1, 2], 'x_vectorized', true);
for run = 1:2   % the first run warms Octave's caches; the second is timed
  tic;
  [st, suc] = SetupStst(funcs, 'parameter', [0.0085, 0.036], 'x', [0; 0], 'contpar', 1, ...
      'step', 1e-4, 'min_bound', [1, 0.002], 'max_bound', [1, 0.0095], 'max_step', [1, 2e-4]);
  st.method.continuation.plot = 0;
  st = br_contn(funcs, st, 40);
  [nunst, dom, triv, st.point] = GetStability(st, 'funcs', funcs);
  ih = find(diff(nunst) == 2, 1);
  [po, suc] = SetupPsol(funcs, st, ih, 'intervals', 40, 'degree', 4, ...
      'max_bound', [1, 0.0095], 'max_step', [1, 2e-5]);
  po.method.continuation.plot = 0;
  po = br_contn(funcs, po, 120);
  tps = arrayfun(@(q) q.parameter(1), po.point);
  [tpmax, ifold] = max(tps);
  [ffuncs, fb, suc] = SetupPOfold(funcs, po, ifold, 'contpar', [1, 2], 'dir', 2, 'step', -1e-5, ...
      'min_bound', [2, 0.033], 'max_bound', [2, 0.0365], 'max_step', [1, 2e-5; 2, 2e-4]);
  fb.method.continuation.plot = 0;
  fb = br_contn(ffuncs, fb, 200);
  t = toc;
end
last = fb.point(end);
printf('DDE-BIFTOOL aero_lift fold curve: %.3f s; %d orbits to the fold at t_p = %.9f (period %.6f); %d fold points to t_d = %.9f, t_p = %.9f, period %.6f\n', ...
       t, numel(po.point), tpmax, po.point(ifold).period, numel(fb.point), last.parameter(2), last.parameter(1), last.period);
