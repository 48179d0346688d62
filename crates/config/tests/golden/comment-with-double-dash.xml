<application name="commented" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance">
  <!-- the ball -- tracked by nothing yet -->
  <entity xsi:type="Entity" id="ball" />
</application>
