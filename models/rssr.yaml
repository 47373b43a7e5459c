# Loop closure and joint substitution of rssr.urdf (convention of Gepetto/example-parallel-robots)
closed_loop: [['coupler_Q', 'rocker_Q']]
type: ['3d']
name_mot: ['crank']
joint_name: ['ball']
joint_type: ['SPHERICAL']
