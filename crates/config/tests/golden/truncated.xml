<?xml version="1.0" encoding="UTF-8"?>
<application xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance">
  <sensor xsi:type="GlobalPositionSensor" id="vision" period="33" />
  <entity xsi:type="AbstractRobot" id="robot1" positionId="vision" />
  <strategy xsi:type="Strategy" id="hold">
    <controlledRobot>robot1</controlledRobot>
