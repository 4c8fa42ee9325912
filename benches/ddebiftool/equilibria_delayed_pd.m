% The work of `maglev analyze equilibria delayed_pd --param kd --range 10 1000`
% in DDE-BIFTOOL, for the row of `cargo bench --bench speed` beside it: the
% branch of equilibria of delayed_pd (paper variant, Wang et al. 2007,
% eq. (5)) in k_d over [10, 1000] V s/m with its stability, Hopf points and
% their first Lyapunov coefficients.
%
% Run (Octave 7.3 from Debian, a DDE-BIFTOOL checkout in DIR):
%   octave --no-gui -q --eval "ddebiftool='DIR'; run('benches/ddebiftool/equilibria_delayed_pd.m')"
% It prints the wall time of the continuation with the detection and
% location of the special points (start-up and path setup excluded), the
% number of points, and each Hopf point. Derivatives are DDE-BIFTOOL's
% finite differences (set_funcs without derivatives).
addpath([ddebiftool '/ddebiftool'], [ddebiftool '/ddebiftool_extra_psol'], ...
        [ddebiftool '/ddebiftool_utilities'], [ddebiftool '/ddebiftool_extra_nmfm']);
N = 320; r = 0.5; M = 500; mu0 = 4*pi*1e-7; ze = 0.008; S = 0.047; g = 9.8;
A1 = N^2*mu0*S; A2 = 4*r/A1; A3 = 2/sqrt(M*A1);
% parameters [kp, kd, ka, tau]; x(:, 1, :) now, x(:, 2, :) delayed by tau
rhs = @(x, p) [x(2, 1, :); x(3, 1, :); ...
    A2*(x(1, 1, :) + ze).*(g - x(3, 1, :)) - A2*ze*g ...
    - A3*sqrt(g - x(3, 1, :)).*(p(1)*x(1, 1, :) + p(2)*x(2, 2, :) + p(3)*x(3, 1, :))];
funcs = set_funcs('sys_rhs', rhs, 'sys_tau', @() 4, 'x_vectorized', true);
for run = 1:2   % the first run warms Octave's caches; the second is timed
  tic;
  [br, suc] = SetupStst(funcs, 'parameter', [2000, 200, 10, 0.045], 'x', [0; 0; 0], 'contpar', 2, ...
      'step', 10, 'min_bound', [2, 10], 'max_bound', [2, 1000], 'max_step', [2, 20]);
  br.method.continuation.plot = 0;
  br = br_contn(funcs, br, 300);
  br = br_rvers(br);
  br = br_contn(funcs, br, 300);
  [br, tf, ind, types] = LocateSpecialPoints(funcs, br);
  t = toc;
end
printf('DDE-BIFTOOL equilibria of delayed_pd in kd: %.3f s, %d points\n', t, numel(br.point));
for i = 1:numel(ind)
  p = br.point(ind(i));
  if isfield(p, 'nmfm') && isfield(p.nmfm, 'L1')
    printf('  %s at kd = %.9f, L1 = %.6e\n', types{i}, p.parameter(2), p.nmfm.L1);
  else
    printf('  %s at kd = %.9f\n', types{i}, p.parameter(2));
  end
end
