<!-- The parallel-manipulator paper's pick-and-place rig (sec. 6): the manipulator with its Xtion and
     cards (card_table.xml), the operator's hand (operator_hand.xml) and the gesture booth
     with its webcam (gesture_booth.xml), away from the rig so the Xtion never sees the hand. -->
<mujoco model="pick_and_place">
  <include file="card_table.xml"/>
  <include file="operator_hand.xml"/>
  <include file="gesture_booth.xml"/>
</mujoco>
