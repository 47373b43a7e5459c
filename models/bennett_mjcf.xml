<!-- Bennett linkage (spatial overconstrained 4R, one degree of freedom) as MJCF.
     Denavit-Hartenberg chain a1 = a3 = 1, alpha1 = alpha3 = pi/3, a2 = a4 = 2/sqrt(3), alpha2 = alpha4 = pi/2,
     offsets 0 (Bennett condition a/sin(alpha) = b/sin(beta)), at the closed configuration with
     theta = (0.7, 2.9465947179464975, -0.7, 3.336590589233089) (solved numerically to 2e-16).
     Each body frame is the frame after its joint rotation; the hinge axes are the body z axes.
     The weld closes link l4 onto the world: a 6d closure.  Generic Bennett configuration:
     rank 3, differential DOF 1, local DOF 1 (a 4R loop would otherwise be rigid). -->
<mujoco model="bennett">
  <worldbody>
    <body name="base">
      <body name="l1" pos="0 0 0" quat="0.939372712847379 0.0 0.0 0.3428978074554513">
        <joint name="1" type="hinge" axis="0 0 1" pos="0 0 0"/>
        <geom type="capsule" fromto="0 0 0 1 0 0" size="0.03"/>
        <body name="l2" pos="1.0 1.86499153980342e-17 0.0" quat="0.08430287016748222 0.048672284784653956 -0.49762536982537525 0.8619124236728025">
          <joint name="2" type="hinge" axis="0 0 1" pos="0 0 0"/>
          <geom type="capsule" fromto="0 0 0 1.1547005383792515 0 0" size="0.03"/>
          <body name="l3" pos="1.1547005383792515 0.0 -6.243393609919855e-18" quat="0.6642368153159851 0.6642368153159852 0.24246536490574874 -0.24246536490574877">
            <joint name="3" type="hinge" axis="0 0 1" pos="0 0 0"/>
            <geom type="capsule" fromto="0 0 0 1 0 0" size="0.03"/>
            <body name="l4" pos="0.9999999999999998 0.0 0.0" quat="-0.08430287016748232 -0.04867228478465398 -0.4976253698253753 0.8619124236728025">
              <joint name="4" type="hinge" axis="0 0 1" pos="0 0 0"/>
              <geom type="capsule" fromto="0 0 0 1.1547005383792515 0 0" size="0.03"/>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <equality>
    <weld name="closure" body1="l4"/>
  </equality>
</mujoco>
