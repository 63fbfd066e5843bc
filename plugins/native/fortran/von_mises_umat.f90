! Finite-strain von Mises (J2) plasticity as an Abaqus UMAT with state variables
! (free-form Fortran 90): exactly deform's built-in `fixed-corotated` law with
! `plasticity = "von-mises"` (crates/materials/src/plastic/von_mises.rs), so that the
! two can be compared to round-off.
!
! Kinematics: multiplicative, F = Fe Fp. The state variables are
!   STATEV(1:9) = Fp^-1 (column-major 3x3), STATEV(10) = alpha (equivalent plastic
!   strain, the hardening variable); NSTATV must be 10.
! An all-zero STATEV(1:9) is the virgin state (Fp^-1 = I): deform's initialising call
! (and Abaqus without SDVINI) hands in zeros.
!
! Each increment, from DFGRD1 = F_{n+1} and the stored Fp^-1:
!   trial      Fe = F_{n+1} Fp^-1
!   criterion  with b = J^(-2/3) Fe Fe^T = Q diag(beta) Q^T, the deviatoric Hencky strain
!              dev e = 1/2 (ln beta_i - mean ln beta), f = 2 mu |dev e| - sqrt(2/3) (sy + H alpha)
!   return     if f > 0: dgamma = f / (2 mu + 2/3 H), k = dgamma / |dev e|,
!              Fe <- Q diag(exp(-k dev e_i)) Q^T Fe, alpha <- alpha + sqrt(2/3) dgamma,
!              Fp^-1 <- F_{n+1}^-1 Fe (isochoric: det Fe is kept)
!   stress     fixed corotated at Fe: tau = 2 mu (Fe - R) Fe^T + lambda J (J - 1) I,
!              sigma = tau / J (Cauchy, returned in STRESS), R the rotation of Fe
!   energy     SSE = mu |Fe - R|^2 + lambda/2 (J - 1)^2 (per unit reference volume)
! DDSDDE is the small-strain elastic tangent (lambda, mu); deform reads only DDSDDE(1,1)
! at F = I (the P-wave modulus lambda + 2 mu).
!
! PROPS(1) = mu, PROPS(2) = lambda, PROPS(3) = yield stress sy, PROPS(4) = hardening
! modulus H (all Pa); NPROPS must be 4. Wrong sizes, or det Fe <= 0 (the return is not
! defined for inverted states), give a NaN STRESS and DDSDDE, which the caller reports.
! Voigt order 11, 22, 33, 12, 13, 23 (NTENS = 6). No SAVEd state: thread-safe.
subroutine umat(stress, statev, ddsdde, sse, spd, scd, rpl, ddsddt, drplde, drpldt, &
                stran, dstran, time, dtime, temp, dtemp, predef, dpred, cmname, ndi, nshr, &
                ntens, nstatv, props, nprops, coords, drot, pnewdt, celent, dfgrd0, dfgrd1, &
                noel, npt, layer, kspt, kstep, kinc)
  use, intrinsic :: ieee_arithmetic, only: ieee_value, ieee_quiet_nan
  implicit none
  character(len=80), intent(in) :: cmname
  integer, intent(in) :: ndi, nshr, ntens, nstatv, nprops, noel, npt, layer, kspt, kstep, kinc
  real(8), intent(inout) :: stress(ntens), statev(*), ddsdde(ntens, ntens)
  real(8), intent(inout) :: sse, spd, scd, rpl, ddsddt(ntens), drplde(ntens), drpldt, pnewdt
  real(8), intent(in) :: stran(ntens), dstran(ntens), time(2), dtime, temp, dtemp
  real(8), intent(in) :: predef(*), dpred(*), props(nprops), coords(3), drot(3, 3), celent
  real(8), intent(in) :: dfgrd0(3, 3), dfgrd1(3, 3)

  integer, parameter :: ii(6) = [1, 2, 3, 1, 1, 2], jj(6) = [1, 2, 3, 2, 3, 3]
  real(8), parameter :: s23 = 0.816496580927726d0 ! sqrt(2/3)
  real(8) :: mu, lam, sy, hard, alpha, fpinv(3, 3), fe(3, 3), b(3, 3), q(3, 3), beta(3)
  real(8) :: l(3), dev(3), nrm, radius, yf, dgamma, k, m(3, 3), r(3, 3), tau(3, 3), eye(3, 3)
  real(8) :: je, nan
  integer :: a, i

  nan = ieee_value(1d0, ieee_quiet_nan)
  eye = 0d0
  do i = 1, 3
    eye(i, i) = 1d0
  end do
  if (nprops /= 4 .or. nstatv /= 10 .or. ntens /= 6) then
    stress = nan
    ddsdde = nan
    return
  end if
  mu = props(1)
  lam = props(2)
  sy = props(3)
  hard = props(4)

  fpinv = reshape(statev(1:9), [3, 3])
  if (all(statev(1:9) == 0d0)) fpinv = eye
  alpha = statev(10)

  fe = matmul(dfgrd1, fpinv)
  je = det3(fe)
  if (.not. (je > 0d0)) then
    stress = nan
    ddsdde = nan
    return
  end if

  ! The von Mises criterion on the deviatoric Hencky strain, and the radial return.
  b = matmul(fe, transpose(fe)) / (je * je)**(1d0 / 3d0)
  call jacobi3(b, beta, q)
  l = log(beta)
  dev = 0.5d0 * (l - sum(l) / 3d0)
  nrm = sqrt(sum(dev**2))
  radius = s23 * (sy + hard * alpha)
  yf = 2d0 * mu * nrm - radius
  if (yf > 0d0) then
    dgamma = yf / (2d0 * mu + 2d0 / 3d0 * hard)
    k = dgamma / nrm
    m = 0d0
    do i = 1, 3
      m = m + exp(-k * dev(i)) * spread(q(:, i), 2, 3) * spread(q(:, i), 1, 3)
    end do
    fe = matmul(m, fe)
    alpha = alpha + s23 * dgamma
    fpinv = matmul(inv3(dfgrd1), fe)
  end if

  ! Fixed corotated stress and energy at Fe.
  je = det3(fe)
  r = polar3(fe)
  tau = 2d0 * mu * matmul(fe - r, transpose(fe)) + lam * je * (je - 1d0) * eye
  do a = 1, 6
    stress(a) = tau(ii(a), jj(a)) / je
  end do
  sse = mu * sum((fe - r)**2) + 0.5d0 * lam * (je - 1d0)**2

  ddsdde = 0d0
  ddsdde(1:3, 1:3) = lam
  do a = 1, 3
    ddsdde(a, a) = lam + 2d0 * mu
    ddsdde(a + 3, a + 3) = mu
  end do

  statev(1:9) = reshape(fpinv, [9])
  statev(10) = alpha

contains

  pure function det3(x) result(d)
    real(8), intent(in) :: x(3, 3)
    real(8) :: d
    d = x(1, 1) * (x(2, 2) * x(3, 3) - x(2, 3) * x(3, 2)) &
      - x(1, 2) * (x(2, 1) * x(3, 3) - x(2, 3) * x(3, 1)) &
      + x(1, 3) * (x(2, 1) * x(3, 2) - x(2, 2) * x(3, 1))
  end function det3

  ! Cofactor matrix, cof(x) = det(x) x^-T.
  pure function cof3(x) result(c)
    real(8), intent(in) :: x(3, 3)
    real(8) :: c(3, 3)
    c(1, 1) = x(2, 2) * x(3, 3) - x(2, 3) * x(3, 2)
    c(1, 2) = x(2, 3) * x(3, 1) - x(2, 1) * x(3, 3)
    c(1, 3) = x(2, 1) * x(3, 2) - x(2, 2) * x(3, 1)
    c(2, 1) = x(1, 3) * x(3, 2) - x(1, 2) * x(3, 3)
    c(2, 2) = x(1, 1) * x(3, 3) - x(1, 3) * x(3, 1)
    c(2, 3) = x(1, 2) * x(3, 1) - x(1, 1) * x(3, 2)
    c(3, 1) = x(1, 2) * x(2, 3) - x(1, 3) * x(2, 2)
    c(3, 2) = x(1, 3) * x(2, 1) - x(1, 1) * x(2, 3)
    c(3, 3) = x(1, 1) * x(2, 2) - x(1, 2) * x(2, 1)
  end function cof3

  pure function inv3(x) result(y)
    real(8), intent(in) :: x(3, 3)
    real(8) :: y(3, 3)
    y = transpose(cof3(x)) / det3(x)
  end function inv3

  ! Rotation of the polar decomposition x = R U (det x > 0): the scaled Newton
  ! iteration X <- (X + X^-T) / 2 on x / max|x_ij| until a step is below sqrt(16 eps)
  ! (quadratic convergence: converged to round-off), as deform's `polar_rotation`; the
  ! eigenvectors of x^T x for ill-conditioned x.
  function polar3(x) result(rot)
    real(8), intent(in) :: x(3, 3)
    real(8) :: rot(3, 3), y(3, 3), nxt(3, 3), c(3, 3), v(3, 3), s(3), scale, d, stop_at
    integer :: it, jv
    scale = maxval(abs(x))
    stop_at = sqrt(16d0 * epsilon(1d0))
    if (scale > 0d0 .and. det3(x) > 1d-3 * scale**3) then
      y = x / scale
      do it = 1, 12
        c = cof3(y)
        d = y(1, 1) * c(1, 1) + y(1, 2) * c(1, 2) + y(1, 3) * c(1, 3)
        if (.not. (d > 0d0)) exit
        nxt = 0.5d0 * (y + c / d)
        if (maxval(abs(nxt - y)) <= stop_at) then
          rot = nxt
          return
        end if
        y = nxt
      end do
    end if
    call jacobi3(matmul(transpose(x), x), s, v)
    c = 0d0
    do jv = 1, 3
      c = c + spread(v(:, jv), 2, 3) * spread(v(:, jv), 1, 3) / sqrt(s(jv))
    end do
    rot = matmul(x, c)
  end function polar3

  ! Eigen-decomposition of a symmetric 3x3 matrix by cyclic Jacobi rotations:
  ! a = v diag(w) v^T, the columns of v orthonormal.
  subroutine jacobi3(a, w, v)
    real(8), intent(in) :: a(3, 3)
    real(8), intent(out) :: w(3), v(3, 3)
    real(8) :: s(3, 3), off, theta, t, c, sn, tau_, g, h
    integer :: sweep, p, qq, kk
    s = a
    v = 0d0
    do p = 1, 3
      v(p, p) = 1d0
    end do
    do sweep = 1, 50
      off = s(1, 2)**2 + s(1, 3)**2 + s(2, 3)**2
      if (off == 0d0) exit
      do p = 1, 2
        do qq = p + 1, 3
          if (s(p, qq) == 0d0) cycle
          theta = (s(qq, qq) - s(p, p)) / (2d0 * s(p, qq))
          t = sign(1d0, theta) / (abs(theta) + sqrt(theta**2 + 1d0))
          c = 1d0 / sqrt(t**2 + 1d0)
          sn = t * c
          tau_ = sn / (1d0 + c)
          h = t * s(p, qq)
          s(p, p) = s(p, p) - h
          s(qq, qq) = s(qq, qq) + h
          s(p, qq) = 0d0
          s(qq, p) = 0d0
          do kk = 1, 3
            if (kk /= p .and. kk /= qq) then
              g = s(kk, p)
              h = s(kk, qq)
              s(kk, p) = g - sn * (h + g * tau_)
              s(p, kk) = s(kk, p)
              s(kk, qq) = h + sn * (g - h * tau_)
              s(qq, kk) = s(kk, qq)
            end if
          end do
          do kk = 1, 3
            g = v(kk, p)
            h = v(kk, qq)
            v(kk, p) = g - sn * (h + g * tau_)
            v(kk, qq) = h + sn * (g - h * tau_)
          end do
        end do
      end do
    end do
    do p = 1, 3
      w(p) = s(p, p)
    end do
  end subroutine jacobi3

end subroutine umat
