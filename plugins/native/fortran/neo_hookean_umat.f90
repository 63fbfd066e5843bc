! Compressible neo-Hookean hyperelasticity as an Abaqus UMAT (free-form Fortran 90), the
! log-J form of deform's built-in `neo-hookean`:
!
!   Psi   = mu/2 (I1 - 3) - mu ln J + lambda/2 (ln J)^2
!   sigma = (mu (b - I) + lambda ln J I) / J          (Cauchy; b = F F^T)
!
! PROPS(1) = mu (Pa), PROPS(2) = lambda (Pa). SSE returns Psi (per unit reference volume).
! DDSDDE is the Abaqus tangent (Jaumann rate of the Kirchhoff stress over J):
!   C = [lambda d_ij d_kl + (mu - lambda ln J)(d_ik d_jl + d_il d_jk)
!        + 1/2 (d_ik tau_jl + tau_ik d_jl + d_il tau_jk + tau_il d_jk)] / J.
! Voigt order 11, 22, 33, 12, 13, 23 (NTENS = 6). No state variables.
subroutine umat(stress, statev, ddsdde, sse, spd, scd, rpl, ddsddt, drplde, drpldt, &
                stran, dstran, time, dtime, temp, dtemp, predef, dpred, cmname, ndi, nshr, &
                ntens, nstatv, props, nprops, coords, drot, pnewdt, celent, dfgrd0, dfgrd1, &
                noel, npt, layer, kspt, kstep, kinc)
  implicit none
  character(len=80), intent(in) :: cmname
  integer, intent(in) :: ndi, nshr, ntens, nstatv, nprops, noel, npt, layer, kspt, kstep, kinc
  real(8), intent(inout) :: stress(ntens), statev(*), ddsdde(ntens, ntens)
  real(8), intent(inout) :: sse, spd, scd, rpl, ddsddt(ntens), drplde(ntens), drpldt, pnewdt
  real(8), intent(in) :: stran(ntens), dstran(ntens), time(2), dtime, temp, dtemp
  real(8), intent(in) :: predef(*), dpred(*), props(nprops), coords(3), drot(3, 3), celent
  real(8), intent(in) :: dfgrd0(3, 3), dfgrd1(3, 3)

  integer, parameter :: ii(6) = [1, 2, 3, 1, 1, 2], jj(6) = [1, 2, 3, 2, 3, 3]
  real(8) :: mu, lam, f(3, 3), b(3, 3), tau(3, 3), d(3, 3), detf, lnj
  integer :: a, c, i, j, k, l

  mu = props(1)
  lam = props(2)
  f = dfgrd1
  detf = f(1, 1) * (f(2, 2) * f(3, 3) - f(2, 3) * f(3, 2)) &
       - f(1, 2) * (f(2, 1) * f(3, 3) - f(2, 3) * f(3, 1)) &
       + f(1, 3) * (f(2, 1) * f(3, 2) - f(2, 2) * f(3, 1))
  lnj = log(detf)
  b = matmul(f, transpose(f))
  d = 0d0
  do i = 1, 3
    d(i, i) = 1d0
  end do
  tau = mu * (b - d) + lam * lnj * d
  do a = 1, 6
    stress(a) = tau(ii(a), jj(a)) / detf
  end do
  sse = 0.5d0 * mu * (b(1, 1) + b(2, 2) + b(3, 3) - 3d0) - mu * lnj + 0.5d0 * lam * lnj**2
  do a = 1, 6
    do c = 1, 6
      i = ii(a); j = jj(a); k = ii(c); l = jj(c)
      ddsdde(a, c) = (lam * d(i, j) * d(k, l) &
                     + (mu - lam * lnj) * (d(i, k) * d(j, l) + d(i, l) * d(j, k)) &
                     + 0.5d0 * (d(i, k) * tau(j, l) + tau(i, k) * d(j, l) &
                              + d(i, l) * tau(j, k) + tau(i, l) * d(j, k))) / detf
    end do
  end do
end subroutine umat
