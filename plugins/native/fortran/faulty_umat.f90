! A UMAT that misbehaves on purpose, for deform's error tests. At rest it is a linear
! elastic law (PROPS(2) = lambda + 2 mu on the DDSDDE diagonal, zero stress); once
! DFGRD1(1,1) exceeds 1.1 it does what PROPS(1) says:
!   1: writes NaN into STRESS;   2: asks for a smaller increment, PNEWDT = 0.5;
!   3: writes STATEV(NSTATV + 1), one past the state variables it was given (a routine
!      that needs more state variables than the scene's nstatv).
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
  integer :: a

  stress = 0d0
  sse = 0d0
  ddsdde = 0d0
  do a = 1, ntens
    ddsdde(a, a) = props(2)
  end do
  if (dfgrd1(1, 1) > 1.1d0) then
    if (nint(props(1)) == 1) then
      stress(1) = ieee_value(stress(1), ieee_quiet_nan)
    else if (nint(props(1)) == 3) then
      statev(nstatv + 1) = 1d0
    else
      pnewdt = 0.5d0
    end if
  end if
end subroutine umat
